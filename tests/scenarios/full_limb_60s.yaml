# The hardest limb of the full-limb sweep (M_H = 0.1 kg, C_H = 0.1 N s/m: 9 rad/s, damping ratio 0.05), trained on
# two short runs, then following the observer's estimate for 60 s.
extends: ../../scenarios/training_full_limb.yaml
name: full_limb_60s
stop: 8.0
fmus:
  human: {parameters: {M_H: 0.1, C_H: 0.1}}
phases:
  - name: train
    runs:
      - name: paper_case1
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}}
      - name: mix_c
        parameters: {human: {x_Hd_amplitude: [0.06, 0.02, 0, 0], x_Hd_omega: [0.35, 3.7, 1, 1], x_Hd_phase: [0, 0.3, 0, 0]}}
  - name: predict
    network_from: fit
    stop: 60.0
    parameters:
      human: {x_Hd_amplitude: [0.04, 0.015, 0, 0], x_Hd_omega: [1.0, 2.7, 1, 1], x_Hd_phase: [0, 0.5, 0, 0]}
      controller: {mode: intention}
