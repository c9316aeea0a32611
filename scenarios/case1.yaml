# yaml-language-server: $schema=scenario.schema.json
# The paper's case 1: x_Hd = 1 + 0.5 sin 2t (paper units), that is s_Hd = 0.05 sin 2t m along the interaction
# axis (L = 0.1 m per paper unit; see training.yaml and docs/departures.md for the mapping).
# Phases: the training and fit of training.yaml, then
#   predict           x_d = estimated x_Hd, computed-torque law (eqs. 14-15)
#   predict_adaptive  the same with the adaptive law (eqs. 17-18), theta_hat starting at half the true values
#   baseline          impedance control on the same human (the paper's Figs. 3-4)
extends: training.yaml
name: case1
description: the paper's case 1 reproduced end to end
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: predict_adaptive
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention, adaptive: true, Gamma: 0.5, theta_hat0: [0.033, 0.0065, 0.01]}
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
report:
  impedance: baseline
  proposed: predict
  proposed_adaptive: predict_adaptive
  paper_figures:  # the figures of the paper's case 1 these reproduce
    impedance_trajectory: Fig. 3
    impedance_force: Fig. 4
    proposed_trajectory: Fig. 5
    proposed_force: Fig. 6
