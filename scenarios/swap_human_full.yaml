# Swapping a component: the paper's case 1 with the full mass-damper-spring limb of eq. (8) (M_H = 0.05 kg,
# C_H = 0.3 N s/m) instead of the paper's spring-only one. The swap is one line, the human's component below;
# system.yaml declares 'interface: human', so a replacement whose ports differ is refused with the differences.
# The pipeline runs with the new person: the same training runs, the fit, predicting and the impedance baseline.
#
# The method itself does not survive this person (README, "Using the FMUs in other tools"): the estimator reads the
# limb's damping and inertial forces as intention, and the loop force -> estimate -> reference filter -> arm has
# gains of about omega^2 C_H / K_H (1/s) and omega^2 M_H / K_H through the arm's acceleration, a step late.
# Measured: the 500 rad/s filter of case 1 diverges at t = 0.086 s; at 100 rad/s the run completes (below).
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
  omega: 2.0
report: {impedance: baseline, proposed: predict}
