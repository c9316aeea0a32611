# yaml-language-server: $schema=scenario.schema.json
# The paper's case 1 (case1.yaml) as a robot would measure it: the sensor FMU (components/sensor.py) between what
# happens and what the estimator and the controller read, with a common force sensor's noise (0.05 N), a 500 Hz
# bandwidth, 2^16-count joint encoders and 2 ms between sensing and use. The paper's forces are of the size of that
# noise (0.07 N rms under impedance control). Measured (python -m orchestrator scenarios/case1_sensed.yaml, and the
# same with one effect on and the others 0): all on, the adaptive run diverges at t = 0.062 s (x_ddot NaN) and the
# run is incomplete; alone, the 500 Hz bandwidth keeps the force reduction at 0.9524 and the 2 ms delay at 0.9532,
# while the noise (t = 0.085 s) and the encoders (t = 3.7 s) drive the adaptive run out of the paper's spring range:
# the paper's adaptive law has no robustness to measurement noise. Without it (sweep_case1_sensing.yaml) every
# effect on gives 0.766, the noise alone 0.775 (docs/real-robot.md). With the sensor's effects off (its
# parameters 0) this is case1.yaml to every digit (tests/test_sensor.py).
extends: case1.yaml
name: case1_sensed
description: the paper's case 1 with the force noise, bandwidth, encoders and latency of a real robot
fmus:
  sensor:
    component: sensor
    parameters: {force_noise_std: 0.05, force_bandwidth: 500.0, encoder_counts: 65536, delay_steps: 2, seed: 1}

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
