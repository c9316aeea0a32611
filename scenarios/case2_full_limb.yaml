# yaml-language-server: $schema=scenario.schema.json
# Case 2's intention (s_Hd = 0.04 sin t m) with a limb of inertia and damping, with the limb model identified from
# training_full_limb.yaml's runs, which never see this trajectory: out-of-sample. Set the limb under
# fmus.human.parameters (M_H kg, C_H N s/m); the phases stay.
extends: training_full_limb.yaml
name: case2_full_limb
description: case 2 with a limb of inertia and damping, estimated by the identified limb model
fmus:
  human: {parameters: {M_H: 0.05, C_H: 0.3}}
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: human.x_dot_axis
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
  omega: 1.0
report: {impedance: baseline, proposed: predict}
