# yaml-language-server: $schema=../scenario.schema.json
# One person of the population (issue 34) with the method as it was tuned for the person of system.yaml:
# reach_sensed_observed.yaml (every sensing effect on, the estimator's position observed) on both held-out
# intentions, the minimum-jerk reaches of reach.yaml and the sum of sines of effects_sines.yaml, each against
# impedance control with the same sensing. The person is three numbers, stiffness_at_rest, M_H and C_H (and the
# arm's carried_mass, the same M_H: it carries the limb's mass, system.yaml); they are trained with the robot on
# their own data. Safety: every run from its start, training included, against half of ISO/TS 15066's limits.
# Lag: at each intention's dominant frequency (metrics.omega unset: 1.62 rad/s for the reaches, the second harmonic
# of their 7.8 s pattern, 2.6 rad/s for the sines). person.yaml is the method that holds for everyone.
# python -m orchestrator scenarios/human_scale/person_today.yaml
extends: reach_sensed_observed.yaml
name: human_scale_person_today
description: one person, trained on their own data, on the held-out reaches and sines through a robot's sensors
fmus:
  human: {parameters: {stiffness_at_rest: 300.0, M_H: 1.5, C_H: 10.0}}
  arm: {parameters: {carried_mass: 1.5}}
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
  - name: predict_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      controller: {mode: intention}
  - name: baseline_sines
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      controller: {mode: impedance}
metrics:
  omega: null
  safety: {max_force: 70.0, max_power: 40.0}
report:
  cases:
    sines: {impedance: baseline_sines, proposed: predict_sines}
