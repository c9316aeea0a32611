# yaml-language-server: $schema=scenario.schema.json
# The training for a limb with inertia and damping: eq. (8) in full, M_H and C_H set below (the sweep and the two
# full-limb cases change only these two numbers). The runs are training.yaml's; what differs:
# - the human is human_full, whose force has M_H (ẍ − ẍ_Hd) + C_H (ẋ − ẋ_Hd) besides the spring;
# - the impedance of the training (and of the baseline) has a virtual mass of 0.3 kg. A sampled impedance controller
#   whose virtual mass is at or below the limb's is unstable whatever the step: the limb's inertial force, measured
#   one sample late, drives the next acceleration by -M_H/M_d times the last (measured: M_d = M_H = 0.1 kg diverges);
#   0.3 kg is three times the heaviest limb of the sweep;
# - the fit identifies the limb (model: limb): M_H, C_H and K_H(x) of eq. (8) by bounded least squares, and the
#   estimator then runs the observer x̂_Hd = x − ŷ, M_H ŷ'' + C_H ŷ' + K_H(x) ŷ = f (components/limb_model.py).
extends: training.yaml
name: training_full_limb
description: impedance-controlled training runs with a limb of inertia and damping, then the limb's identification
fmus:
  human:
    component: human_full
    parameters: {M_H: 0.05, C_H: 0.3}   # kg, N s/m: the limb (set these; nothing else changes)
  controller:
    parameters: {M_d: 0.3}              # kg, the impedance's virtual mass (training and baseline)
record:
  - arm.x[1]
  - arm.x[2]
  - human.x_Hd
  - human.x_Hd_dot      # the intention's velocity and acceleration: the identification's target derivatives
  - human.x_Hd_ddot
  - human.x_axis
  - human.x_dot_axis    # the limb's velocity and acceleration along the axis, as its force saw them
  - human.x_ddot_axis
  - human.f_axis
  - estimator.z_f
  - estimator.z_x
  - estimator.z_x_dot
  - estimator.x_hat_Hd
  - estimator.outside
  - controller.e[1]
  - controller.e[2]
phases:
  - name: fit
    kind: fit
    model: limb
    data: [train]
    inputs: {f: human.f_axis, x: human.x_axis, x_dot: human.x_dot_axis, x_ddot: human.x_ddot_axis}
    target: human.x_Hd
    target_derivatives: [human.x_Hd_dot, human.x_Hd_ddot]
    nodes_per_input: 11     # K_H(x): 11 Gaussians along x
    width_scale: 0.8
    margin: 0.05
    ridge: 1.0e-10
    decimate: 5
