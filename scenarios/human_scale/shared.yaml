# yaml-language-server: $schema=../scenario.schema.json
# A shared robot (issue 34): trained with the person of person.yaml (300 N/m, 1.5 kg, 10 N s/m, on their own data),
# then taken over by another, here a stiff, light, well damped one (600 N/m, 0.8 kg, 30 N s/m), on the held-out
# reaches and sines from the moment they take the handle (each run's start). The robot adapts online: its
# estimator identifies the limb it now holds from the force and the motion in the 5-50 Hz band (limb_memory 20 s,
# learning only from band forces its model mispredicts by more than 0.25 N; components.limb_adaptation), and its
# observer inverts what it identified. `unadapted*` is the same robot keeping the trained limb. The metrics are
# taken from 10 s after the takeover on. sweep_shared.yaml hands the robot to each corner of the population's box.
# python -m orchestrator scenarios/human_scale/shared.yaml
extends: person.yaml
name: human_scale_shared
description: a robot trained with one person, taken over by another, identifying the new limb online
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
  - estimator.limb_M_H
  - estimator.limb_C_H
  - estimator.limb_stiffness_scale
  - controller.e[1]
  - controller.e[2]
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      arm: {carried_mass: 0.8}
      estimator: {limb_memory: 20.0, limb_dead_zone: 0.25}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      arm: {carried_mass: 0.8}
      controller: {mode: impedance}
  - name: predict_sines
    network_from: fit
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      arm: {carried_mass: 0.8}
      estimator: {limb_memory: 20.0, limb_dead_zone: 0.25}
      controller: {mode: intention}
  - name: baseline_sines
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      arm: {carried_mass: 0.8}
      controller: {mode: impedance}
  - name: unadapted
    network_from: fit
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      arm: {carried_mass: 0.8}
      estimator: {limb_memory: 0.0}
      controller: {mode: intention}
  - name: unadapted_sines
    network_from: fit
    parameters:
      human: {stiffness_at_rest: 600.0, M_H: 0.8, C_H: 30.0,
              trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      arm: {carried_mass: 0.8}
      estimator: {limb_memory: 0.0}
      controller: {mode: intention}
metrics:
  window: [10.0, 20.0]
report:
  cases:
    sines: {impedance: baseline_sines, proposed: predict_sines}
    unadapted: {impedance: baseline, proposed: unadapted}
    unadapted_sines: {impedance: baseline_sines, proposed: unadapted_sines}
