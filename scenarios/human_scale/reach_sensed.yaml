# yaml-language-server: $schema=../scenario.schema.json
# reach.yaml as a robot measures it: the sensor FMU between what happens and what the estimator and the controller
# read, with a common force sensor's noise (σ 0.05 N), a 500 Hz bandwidth, 2^16-count joint encoders and 2 ms
# between sensing and use (the wiring of ../case1_sensed.yaml). The limb is identified from the training runs'
# true values, as on a bench before the robot is used.
#
# Measured (issue 24), with the limb's mass carried by the arm (system.yaml): the run completes, force
# reduction 0.432 over 5-20 s (impedance 3.09 N rms, proposed 1.75 N; lag 0.16° at the reaches' fundamental,
# estimation error 0.25 mm rms),
# against 0.933 without the sensors (reach.yaml). On 2 s runs with one effect at a time: the noise 0.9407, the
# bandwidth 0.9415, the 2-sample delay 0.9415, the encoders 0.6652: the encoders' quantisation is what is lost, and
# through the estimator: with it reading the true position (the controller the encoders'), 0.9399; the other way
# round, 0.6753. The estimate x̂_Hd = x − ŷ steps with each count, and the reference filter turns the steps into
# accelerations that the person's 1.5 kg feels. reach_sensed_observed.yaml holds it: 0.930 with every effect on.
# Before the mass was carried, any delay of the force diverged (see system.yaml).
extends: reach.yaml
name: human_scale_reach_sensed
description: held-out reaches of a human-scale person, with the force noise, bandwidth, encoders and latency of a robot
fmus:
  sensor:
    component: sensor
    parameters: {force_noise_std: 0.05, force_bandwidth: 500.0, encoder_counts: 65536, delay_steps: 2, seed: 1,
                 l1: 0.4, l2: 0.4}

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
  # what the estimator and the controller read: the sensors' (the force and the position sampled together)
  - sensor.f_measured -> estimator.f
  - sensor.x_measured -> estimator.x
  - sensor.x_dot_measured -> estimator.x_dot
  - sensor.q_measured -> controller.q
  - sensor.q_dot_measured -> controller.q_dot
  - sensor.x_measured -> controller.x
  - sensor.x_dot_measured -> controller.x_dot
  - sensor.f_measured -> controller.f
  - estimator.x_hat_Hd -> controller.x_hat_Hd
  - controller.tau -> arm.tau
