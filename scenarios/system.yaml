# yaml-language-server: $schema=scenario.schema.json
# The co-simulated system every scenario here extends: the four FMUs, their wiring, the time grid, the signals.
# Run on its own it is one impedance-controlled run of the paper's case-1 human (the FMUs' defaults).
#
# Units (the paper's numbers do not fit its own 0.4 m arm; see docs/departures.md):
# one paper length unit is L = 0.1 m along the interaction axis, the axis tangent to the reach circle at the initial
# end-effector point q0 = (pi/6, pi/6); the paper coordinate is xi = 1 + s/L. So
#   paper x_Hd = 1 + 0.5 sin 2t            ->  s_Hd = 0.05 sin 2t m            (the human FMU's default)
#   paper human  sin x (x - x_Hd) = f      ->  f = sin(1 + s/L)(s - s_Hd)/L    (stiffness_law paper_sine, L = 0.1 m)
#   paper impedance 0.01 xdd + 0.1 xd = f  ->  M_d = 0.1 kg, C_d = 1 N s/m, G_d = 0, rest x_0 = x(q0)
name: system
description: the four FMUs wired for training and predicting (the controller's mode decides which)
step: 0.001          # s, the communication step
start: 0.0
stop: 20.0           # s, each run
algorithm: gauss-seidel

fmus:
  arm: {component: arm}
  human: {component: human, interface: human}   # swap in another limb: change 'component' (or give 'path')
  estimator:
    component: estimator
    parameters: {inputs: "f,x"}
  controller:
    component: controller
    parameters:
      mode: impedance
      M_d: 0.1       # kg   (paper 0.01 per length unit)
      C_d: 1.0       # N s/m (paper 0.1 per length unit)
      G_d: 0.0
      K: 50.0        # N s/m, gain of eq. (14): not given by the paper
      gamma: 20.0    # 1/s, eq. (15): not given by the paper
      filter_omega: 500.0   # rad/s, reference filter on the estimate (intention mode)

connections:
  - arm.x[1] -> human.x[1]
  - arm.x[2] -> human.x[2]
  - arm.x_dot[1] -> human.x_dot[1]
  - arm.x_dot[2] -> human.x_dot[2]
  - arm.x_ddot[1] -> human.x_ddot[1]   # used by a limb with inertia (human_full); the default one ignores it
  - arm.x_ddot[2] -> human.x_ddot[2]
  - human.f[1] -> arm.f[1]
  - human.f[2] -> arm.f[2]
  - human.f[1] -> estimator.f[1]
  - human.f[2] -> estimator.f[2]
  # the estimator takes the position where the human's force was computed: the same as arm.x within a
  # Gauss-Seidel step, and the consistent (f, x) pair under Jacobi masters (libcosim, Ecos), where arm.x is newer
  - human.x_contact[1] -> estimator.x[1]
  - human.x_contact[2] -> estimator.x[2]
  - human.x_dot_contact[1] -> estimator.x_dot[1]
  - human.x_dot_contact[2] -> estimator.x_dot[2]
  - arm.q[1] -> controller.q[1]
  - arm.q[2] -> controller.q[2]
  - arm.q_dot[1] -> controller.q_dot[1]
  - arm.q_dot[2] -> controller.q_dot[2]
  - arm.x[1] -> controller.x[1]
  - arm.x[2] -> controller.x[2]
  - arm.x_dot[1] -> controller.x_dot[1]
  - arm.x_dot[2] -> controller.x_dot[2]
  - human.f[1] -> controller.f[1]
  - human.f[2] -> controller.f[2]
  - estimator.x_hat_Hd -> controller.x_hat_Hd
  - controller.tau[1] -> arm.tau[1]
  - controller.tau[2] -> arm.tau[2]

record:
  - arm.x[1]            # the end effector (m), a state: the same in every sampling convention
  - arm.x[2]
  - human.x_Hd          # the human's intention along the axis (m)
  - human.x_axis        # the arm's position along the axis (m)
  - human.f_axis        # the interaction force along the axis (N)
  - estimator.z_f       # network inputs: force, position, velocity along the axis
  - estimator.z_x
  - estimator.z_x_dot
  - estimator.x_hat_Hd  # the estimate (m)
  - estimator.outside   # 1 while the estimator's inputs are outside its trained region
  - controller.e[1]
  - controller.e[2]

