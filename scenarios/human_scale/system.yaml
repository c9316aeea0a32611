# yaml-language-server: $schema=../scenario.schema.json
# A person and a robot at human scale (issue 24): the system of ../system.yaml with
# - a human-sized arm: two 0.4 m links of 2 kg (uniform rods: I = m l²/12), starting at q0 = (30°, 90°), so the
#   end effector is 0.57 m from the shoulder and reaches of ±0.2 m along the axis stay in the workspace (0.6 m from
#   the shoulder at their ends) and away from the elbow's singularity; the paper's arm (0.2 m links, q0 = (30°, 30°))
#   would leave its 0.4 m reach 0.1 m along the tangent;
# - a person of eq. (8) with an endpoint stiffness of 300 N/m at rest, a mass of 1.5 kg and a damping of 10 N s/m
#   (Tsuji et al. 1995; Mussa-Ivaldi, Hogan, Bizzi 1985): the paper's position-dependent law scaled to it,
#   K_H = scale sin(1 + s/L)/L with L = 0.3 m (a spring over -0.3 < s < 0.64 m, 117 to 357 N/m over ±0.2 m) and
#   scale = 300 L / sin 1;
# - the interaction axis tangent to the reach circle at q0, set alike in every FMU (origin x(q0), direction ⟂ x);
# - the controller's model of the arm the arm's, its impedance heavier than the limb (M_d = 4.5 kg: a sampled
#   impedance whose virtual mass is at or below the limb's is unstable, see ../training_full_limb.yaml), its gains
#   for a 2 kg arm (K = 200 N s/m, γ = 20 /s), its reference as fast as a reach (1 m/s, 20 m/s²);
# - the limb's mass carried by the arm (carried_mass = M_H along the axis; change them together): the arm integrates the hand's inertia with
#   its own and takes M_H (dᵀẍ) d out of the force it receives. The same eq. (8); without it the inertial force is
#   computed from the arm's acceleration of the step before, an explicit coupling of two masses that is unstable
#   (the "added mass" instability of partitioned simulation) once the force reaches the controller late and M_H
#   exceeds the arm's least apparent mass (0.67 kg here): measured, a 2-sample force delay diverges at M_H = 1.0 kg
#   and completes at 0.6 kg; with the mass carried it completes at 1.5 kg.
extends: ../system.yaml
name: human_scale_system
description: a human-sized arm and a person of human stiffness, mass and damping
fmus:
  arm:
    parameters: {m1: 2.0, m2: 2.0, l1: 0.4, l2: 0.4, I1: 0.026666666666666672, I2: 0.026666666666666672, lc1: 0.2,
                 lc2: 0.2, q0: [0.5235987755982988, 1.5707963267948966],
                 carried_mass: 1.5, carried_direction: [-0.9659258262890682, 0.25881904510252096]}
  human:
    parameters:
      axis_origin: [0.1464101615137756, 0.5464101615137755]
      axis_direction: [-0.9659258262890682, 0.25881904510252096]
      length_unit: 0.3
      stiffness_scale: 106.9555595200309
      M_H: 1.5
      C_H: 10.0
  estimator:
    parameters:
      axis_origin: [0.1464101615137756, 0.5464101615137755]
      axis_direction: [-0.9659258262890682, 0.25881904510252096]
  controller:
    parameters:
      axis_origin: [0.1464101615137756, 0.5464101615137755]
      axis_direction: [-0.9659258262890682, 0.25881904510252096]
      x_0: [0.1464101615137756, 0.5464101615137755]
      m1: 2.0
      m2: 2.0
      l1: 0.4
      l2: 0.4
      I1: 0.026666666666666672
      I2: 0.026666666666666672
      lc1: 0.2
      lc2: 0.2
      theta_hat0: [0.2666666666666667, 0.05333333333333334, 0.08000000000000002]   # half of θ (Property 3)
      M_d: 4.5
      C_d: 15.0
      K: 200.0
      gamma: 20.0
      max_reference_speed: 1.0
      max_reference_acceleration: 20.0
