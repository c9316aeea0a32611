# yaml-language-server: $schema=../scenario.schema.json
# Generalisation: a person four times softer, 40 mm at 1.5 rad/s, with the network case 1 trained
# (run scenarios/case1.yaml first; it writes results/case1/fit.npz).
extends: ../system.yaml
name: generalisation_softer_x0.25
phases:
  - name: predict
    network_from: case1/fit  # the network case 1 trained, found under the results root
    parameters:
      human: {x_Hd_amplitude: [0.04,0,0,0], x_Hd_omega: [1.5,1,1,1], x_Hd_phase: [0,0,0,0], stiffness_scale: 0.25}
      controller: {mode: intention}
  - name: predict_online   # the same, with the network adapted online (estimator adapt_gain, docs/reproducing-the-paper.md)
    network_from: case1/fit
    parameters:
      human: {x_Hd_amplitude: [0.04,0,0,0], x_Hd_omega: [1.5,1,1,1], x_Hd_phase: [0,0,0,0], stiffness_scale: 0.25}
      estimator: {adapt_gain: 300.0}   # 1/s
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.04,0,0,0], x_Hd_omega: [1.5,1,1,1], x_Hd_phase: [0,0,0,0], stiffness_scale: 0.25}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
report:
  impedance: baseline
  proposed: predict
  cases:
    online: {impedance: baseline, proposed: predict_online}
