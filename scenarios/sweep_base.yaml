# yaml-language-server: $schema=scenario.schema.json
# The base of the shipped studies: case 1's predicting phase and impedance baseline, with the network case 1
# trained (run scenarios/case1.yaml first; it writes results/case1/fit.npz). A sweep sets the values it varies
# in both phases, so that the baseline meets the same person and the same intention.
extends: system.yaml
name: sweep_base
phases:
  - name: predict
    network_from: case1/fit  # the network case 1 trained, found under the results root
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0], stiffness_scale: 1.0}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0], stiffness_scale: 1.0}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
report: {impedance: baseline, proposed: predict}
