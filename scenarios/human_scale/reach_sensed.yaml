# reach.yaml as a robot measures it: the sensor FMU between what happens and what the estimator and the controller
# read, with a common force sensor's noise (σ 0.05 N), a 500 Hz bandwidth, 2^16-count joint encoders and 2 ms
# between sensing and use (the wiring of ../case1_sensed.yaml). The limb is identified from the training runs'
# true values, as on a bench before the robot is used.
#
# Measured (issue 24, open): this diverges within 0.13 s, already in the impedance-controlled training. On 2 s runs
# with one effect at a time: the noise (0.9387), the bandwidth (0.9415) and the encoders' delay-free quantisation
# complete (the encoders at a force reduction of 0.11 only); any delay of the force (1 or 2 samples) diverges, while
# the same delay of the kinematics alone does not (0.9412). With the limb's mass M_H = 0 the delayed force is stable
# (0.9233); a virtual mass M_d of 9, 15 or 30 kg does not help, nor does dropping eq. (14)'s + f. The likely cause:
# the limb's inertial force M_H (ẍ − ẍ_Hd) is computed from the arm's acceleration of the step before (an explicit
# coupling of two masses, the "added mass" instability of partitioned simulation when M_H exceeds the arm's
# apparent mass), which eq. (14)'s + f cancels only while the force is measured without delay. Measured with the
# force delayed 2 samples: M_H = 0.3 and 0.6 kg complete (0.9222, 0.9167), 1.0 kg diverges (t = 0.28 s); the arm's
# apparent mass at q0 is 0.67 to 2.67 kg (1.67 kg along the axis).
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
