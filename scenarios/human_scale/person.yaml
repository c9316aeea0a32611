# yaml-language-server: $schema=../scenario.schema.json
# One person of the population (issue 34), with what holds for every person of it (docs/real-robot.md, "People as
# they vary"); person_today.yaml is the same person with the method as it was tuned for one:
# - the controller follows the estimate led by the robot's own lags (estimator lead_time, its output x_reference
#   wired to the controller): the residual force is the identified limb's impedance times the robot's lag behind the
#   estimate, f = Ẑ_H (x − x̂_Hd), so a stiffer person paid more for the same lag. The lag measured without the lead
#   is a pure delay of 5.7 ms (its best fit leaves 6 % of the error): the reference filter's 2ζ/ω_f = 4 ms and
#   1.7 ms of sensing (the 2-sample delay, the 500 Hz force sensor, the position observer);
# - the reference accelerates at most at 5 m/s² (max_reference_acceleration; was 20): the hand's own mass feels the
#   robot's acceleration, 12.5 N for the range's heaviest hand of 2.5 kg (50 N at 20 m/s², the start's spike). The
#   held-out intentions need at most 1.4 m/s² (reaches) and 1.9 m/s² (sines). It holds for whoever takes the
#   handle, so it is set from the range, not from the person identified (shared.yaml);
# - the person takes the handle where it is: each training trial's intention moves into its pattern from the hand
#   over 1 s (human engage_time, a minimum-jerk blend; a reach lasts 0.8-1.5 s). Without it mix_b begins 116 mm
#   away and a 600 N/m person pulls 70 N on a handle that has not moved, before any controller acts. The held-out
#   intentions keep their abrupt starts (the reaches 50 mm away, the sines at 26 mm and 0.47 m/s): the robot's own
#   start is what they test.
# python -m orchestrator scenarios/human_scale/person.yaml
extends: person_today.yaml
name: human_scale_person
description: one person of the population, the estimate led by the robot's lags, the reference's acceleration bounded
fmus:
  human: {parameters: {engage_time: 1.0}}
  estimator: {parameters: {lead_time: 0.0057}}
  controller: {parameters: {max_reference_acceleration: 5.0}}
connections:
  - arm.x -> human.x
  - arm.x_dot -> human.x_dot
  - arm.x_ddot -> human.x_ddot
  - human.f -> arm.f
  # what the sensors see: the force where it acts, the joints and the end effector
  - human.f -> sensor.f
  - arm.q -> sensor.q
  - arm.q_dot -> sensor.q_dot
  - arm.x -> sensor.x
  - arm.x_dot -> sensor.x_dot
  # what the estimator and the controller read: the sensors'
  - sensor.f_measured -> estimator.f
  - sensor.x_measured -> estimator.x
  - sensor.x_dot_measured -> estimator.x_dot
  - sensor.q_measured -> controller.q
  - sensor.q_dot_measured -> controller.q_dot
  - sensor.x_measured -> controller.x
  - sensor.x_dot_measured -> controller.x_dot
  - sensor.f_measured -> controller.f
  # the controller's reference: the estimate led by lead_time (x_hat_Hd itself stays the estimate the metrics read)
  - estimator.x_reference -> controller.x_hat_Hd
  - controller.tau -> arm.tau
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: impedance}
  - name: predict_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      controller: {mode: intention}
  - name: baseline_sines
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      controller: {mode: impedance}
