# yaml-language-server: $schema=scenario.schema.json
# Swapping a component: the paper's case 1 with the full mass-damper-spring limb of eq. (8) (M_H = 0.05 kg,
# C_H = 0.3 N s/m) instead of the paper's spring-only one. The swap is one line, the human's component below;
# system.yaml declares 'interface: human', so a replacement whose ports differ is refused with the differences.
# The pipeline runs with the new person: the same training runs, the fit, predicting and the impedance baseline.
#
# The paper's method does not survive this person (docs/limb-with-inertia.md): its static estimate reads the
# limb's inertial force as intention, so the reference carries the arm's own acceleration, a step late. Measured:
# before the estimate was bounded, case 1's 500 rad/s filter diverged at t = 0.086 s; with the bounds it runs to the
# end but the force is 8 to 9 times the impedance baseline's. case1_full_limb.yaml is the design that works.
extends: training.yaml
name: swap_human_full
fmus:
  human: {component: human_full}
  controller: {parameters: {filter_omega: 100.0}}
phases:
  - name: predict
    network_from: fit
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}
      controller: {mode: impedance}
metrics:
  window: [5.0, 20.0]
  force: human.f_axis
  position: human.x_axis
  velocity: estimator.z_x_dot
  intention: human.x_Hd
  estimate: estimator.x_hat_Hd
  outside: estimator.outside   # 1 while the estimator's inputs are outside its trained region
  omega: 2.0
report: {impedance: baseline, proposed: predict}
