# yaml-language-server: $schema=scenario.schema.json
# Case 1's intention (s_Hd = 0.05 sin 2t m) with a limb of inertia and damping (eq. 8 in full): the training and the
# limb's identification of training_full_limb.yaml, then following the observer's estimate, and the impedance
# baseline on the same limb. Set the limb under fmus.human.parameters (M_H kg, C_H N s/m); the phases stay.
# Case 1's trajectory is among the training runs (paper_case1): this case is in-sample; case2_full_limb is not.
extends: training_full_limb.yaml
name: case1_full_limb
description: case 1 with a limb of inertia and damping, estimated by the identified limb model
fmus:
  human: {parameters: {M_H: 0.05, C_H: 0.3}}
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
  velocity: human.x_dot_axis
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
  omega: 2.0
report: {impedance: baseline, proposed: predict}
