# yaml-language-server: $schema=scenario.schema.json
# The training of the intention estimator, on its own: the robot is compliant (impedance control, eq. 13), the
# human leads, and the network (eqs. 10-12) is fitted to what was recorded. case1.yaml and case2.yaml extend this
# file, so both use exactly this training; neither case 2's trajectory nor a scaled copy of it is among the runs.
# The units and the wiring are in system.yaml.
extends: system.yaml
name: training
description: impedance-controlled training runs with several human intentions, then the RBF fit
phases:
  - name: train
    kind: simulate
    # x_Hd = sum of a_k sin(w_k t + phi_k), in metres along the axis. The paper trains on one run of its case-1
    # trajectory; one run alone leaves the estimator blind where the predicting phase goes (f near 0 with the arm
    # moving), so six more runs mix slow and fast components (0.25 to 3.7 rad/s, 10 to 65 mm).
    runs:
      - name: paper_case1
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}}
      - name: mix_a
        parameters: {human: {x_Hd_amplitude: [0.04, 0.025, 0, 0], x_Hd_omega: [0.7, 2.9, 1, 1], x_Hd_phase: [0, 1.0, 0, 0]}}
      - name: mix_b
        parameters: {human: {x_Hd_amplitude: [0.035, 0.03, 0, 0], x_Hd_omega: [1.3, 0.45, 1, 1], x_Hd_phase: [0.5, 2.0, 0, 0]}}
      - name: mix_c
        parameters: {human: {x_Hd_amplitude: [0.06, 0.02, 0, 0], x_Hd_omega: [0.35, 3.7, 1, 1], x_Hd_phase: [0, 0.3, 0, 0]}}
      - name: mix_d
        parameters: {human: {x_Hd_amplitude: [0.03, 0.035, 0, 0], x_Hd_omega: [2.4, 0.9, 1, 1], x_Hd_phase: [1.2, 0.1, 0, 0]}}
      - name: mix_e
        parameters: {human: {x_Hd_amplitude: [0.045, 0.02, 0, 0], x_Hd_omega: [1.6, 0.55, 1, 1], x_Hd_phase: [0, 1.7, 0, 0]}}
      - name: slow
        parameters: {human: {x_Hd_amplitude: [0.065, 0.01, 0, 0], x_Hd_omega: [0.25, 1.7, 1, 1], x_Hd_phase: [0.4, 0, 0, 0]}}
  - name: fit
    kind: fit
    data: [train]
    inputs: {f: estimator.z_f, x: estimator.z_x}   # the intention is a function of (f, x) for this human
    target: human.x_Hd
    nodes_per_input: 11     # an 11 x 11 grid of Gaussians on the normalised inputs
    width_scale: 0.8        # width = 0.8 grid spacings
    margin: 0.05
    method: least_squares
    ridge: 1.0e-10
    decimate: 5             # every 5th sample (5 ms)
