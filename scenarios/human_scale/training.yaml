# yaml-language-server: $schema=../scenario.schema.json
# Training at human scale: impedance-controlled runs of the person of system.yaml with reaching intentions (sines
# of 0.1 to 0.2 m at 0.2 to 0.9 Hz, and minimum-jerk reaches of 0.1 to 0.25 m), then the limb's identification (M_H, C_H,
# K_H(x) of eq. 8; the estimator then runs the observer of components/limb_model.py), as ../training_full_limb.yaml.
# The held-out reaches of reach.yaml are none of these.
extends: system.yaml
name: human_scale_training
description: impedance-controlled training runs of a human-scale person, then the limb's identification
record:
  - arm.x[1]
  - arm.x[2]
  - human.x_Hd
  - human.x_Hd_dot
  - human.x_Hd_ddot
  - human.x_axis
  - human.x_dot_axis
  - human.x_ddot_axis
  - human.f_axis
  - estimator.z_f
  - estimator.z_x
  - estimator.z_x_dot
  - estimator.x_hat_Hd
  - estimator.outside
  - controller.e[1]
  - controller.e[2]
phases:
  - name: train
    kind: simulate
    runs:
      - name: sine_slow
        parameters: {human: {x_Hd_amplitude: [0.15, 0, 0, 0], x_Hd_omega: [1.3, 1, 1, 1]}}
      - name: sine_fast
        parameters: {human: {x_Hd_amplitude: [0.1, 0, 0, 0], x_Hd_omega: [5.5, 1, 1, 1]}}
      - name: mix_a
        parameters: {human: {x_Hd_amplitude: [0.12, 0.05, 0, 0], x_Hd_omega: [2.1, 4.4, 1, 1], x_Hd_phase: [0, 1.0, 0, 0]}}
      - name: mix_b
        parameters: {human: {x_Hd_amplitude: [0.09, 0.08, 0, 0], x_Hd_omega: [3.3, 1.6, 1, 1], x_Hd_phase: [0.5, 2.0, 0, 0]}}
      - name: reaches_a
        parameters: {human: {trajectory: reaches, reach_count: 2, reach_targets: [-0.075, 0.075, 0, 0],
                             reach_durations: [0.9, 1.3, 1, 1], reach_pauses: [0.6, 0.9, 1, 1]}}
      - name: reaches_b
        parameters: {human: {trajectory: reaches, reach_count: 3, reach_targets: [0.0, 0.15, -0.1, 0],
                             reach_durations: [1.2, 1.0, 1.4, 1], reach_pauses: [0.5, 0.8, 0.7, 1]}}
  - name: fit
    kind: fit
    model: limb
    data: [train]
    inputs: {f: human.f_axis, x: human.x_axis, x_dot: human.x_dot_axis, x_ddot: human.x_ddot_axis}
    target: human.x_Hd
    target_derivatives: [human.x_Hd_dot, human.x_Hd_ddot]
    nodes_per_input: 11
    width_scale: 0.8
    margin: 0.05
    ridge: 1.0e-10
    decimate: 5
