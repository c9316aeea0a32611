# yaml-language-server: $schema=scenario.schema.json
# The base of the full-limb sweep: one training and identification of the limb (training_full_limb.yaml), then the
# identified observer and the impedance baseline on case 1's intention (in-sample: a training run) and on case 2's
# (out-of-sample). The sweep sets the limb's M_H and C_H; the phases stay.
extends: training_full_limb.yaml
name: sweep_full_limb_base
phases:
  - name: predict_case1
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: baseline_case1
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: impedance}
  - name: predict_case2
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: baseline_case2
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
  outside: estimator.outside
report:
  impedance: baseline_case1
  proposed: predict_case1
  cases:
    case2: {impedance: baseline_case2, proposed: predict_case2}
