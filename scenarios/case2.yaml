# yaml-language-server: $schema=scenario.schema.json
# The paper's case 2: the human changes intention to x_Hd = 1 + 0.4 sin t (paper units), that is
# s_Hd = 0.04 sin t m. The network is the one case 1 uses: the same training runs and fit (training.yaml), which
# never see this trajectory or a scaled copy of it. The proposed-method trajectory is the paper's Fig. 7.
extends: training.yaml
name: case2
description: the paper's case 2, with the network trained for case 1
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: predict_adaptive
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention, adaptive: true, Gamma: 0.5, theta_hat0: [0.033, 0.0065, 0.01]}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.04, 0, 0, 0], x_Hd_omega: [1.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
  omega: 1.0
report:
  impedance: baseline
  proposed: predict
  proposed_adaptive: predict_adaptive
  figures:
    proposed_trajectory: fig7_case2_tracking.png
  paper_figures:  # the paper shows case 2's tracking only (Fig. 7)
    impedance_trajectory: null
    impedance_force: null
    proposed_trajectory: Fig. 7
    proposed_force: null
