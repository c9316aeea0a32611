extends: ../scenarios/small.yaml
name: x
phases:
  - name: fit
    kind: fit
    model: limb
    data: [train]
    inputs: {f: human.f_axis, x: human.x_axis}
    target: human.x_Hd
    target_derivatives: [human.x_Hd_dot, human.x_Hd_ddot]
