# yaml-language-server: $schema=scenario.schema.json
# Case 1 under a Jacobi master, as libcosim and Ecos run it: every feedthrough connection carries one step of
# delay, so the controller's torque acts on measurements a step old. Measured: the 500 rad/s reference filter of
# case 1 then diverges (t = 1.48 s); 200 rad/s is stable with the computed-torque law, while the adaptive law
# still diverges (t = 6.8 s), so this scenario has no adaptive phase. It is the scenario docs/fmus-in-other-tools.md exports to SSP
# and runs in the other engines: python -m orchestrator export-ssp scenarios/case1_jacobi.yaml --out DIR
extends: training.yaml
name: case1_jacobi
algorithm: jacobi
fmus:
  controller: {parameters: {filter_omega: 200.0}}
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
  omega: 2.0
report: {impedance: baseline, proposed: predict}
