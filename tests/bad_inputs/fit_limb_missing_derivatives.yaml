extends: ../scenarios/small.yaml
name: x
phases:
  - name: fit
    kind: fit
    model: limb
    data: [train]
    inputs: {f: human.f_axis, x: human.x_axis, x_dot: human.x_dot_axis, x_ddot: human.x_ddot_axis}
    target: human.x_Hd
