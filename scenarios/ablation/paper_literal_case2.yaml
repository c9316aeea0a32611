# yaml-language-server: $schema=../scenario.schema.json
# Ablation: the paper's literal training (paper_literal_case1.yaml), tested on case 2.
extends: paper_literal_case1.yaml
name: ablation_paper_literal_case2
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
metrics: {omega: 1.0}
