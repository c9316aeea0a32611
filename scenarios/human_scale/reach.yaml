# yaml-language-server: $schema=../scenario.schema.json
# Held-out reaches at human scale: minimum-jerk moves of 0.15 m (0.8 to 1.5 s, pauses of 0.5 to 1 s) that no
# training run made, followed by the robot with the identified limb's estimate, against impedance control.
extends: training.yaml
name: human_scale_reach
description: held-out minimum-jerk reaches of a human-scale person, proposed method against impedance control
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9]}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9]}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: human.x_dot_axis
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside
  omega: 0.8055   # rad/s: the reach pattern repeats every 7.8 s; a reach is no sine, so lag is its fundamental's
report: {impedance: baseline, proposed: predict}
