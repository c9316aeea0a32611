# A small version of case 1 for the tests: two short training runs, a small network, predict and baseline.
extends: ../../scenarios/system.yaml
name: small
stop: 0.4
record_every: 2
phases:
  - name: train
    runs:
      - name: a
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1]}}
      - name: b
        parameters: {human: {x_Hd_amplitude: [0.03, 0.02, 0, 0], x_Hd_omega: [3.0, 7.0, 1, 1]}}
  - name: fit
    kind: fit
    data: [train]
    inputs: {f: estimator.z_f, x: estimator.z_x}
    target: human.x_Hd
    nodes_per_input: 4
  - name: predict
    network_from: fit
    parameters: {controller: {mode: intention}}
  - name: baseline
    parameters: {controller: {mode: impedance}}
metrics:
  window: [0.1, 0.4]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  omega: 2.0
report:
  impedance: baseline
  proposed: predict
