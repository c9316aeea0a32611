extends: ../scenarios/small.yaml
name: x
phases:
  - name: fit
    kind: fit
    data: [train]
    inputs: {f: estimator.z_f, x_ddot: human.x_ddot_axis}
    target: human.x_Hd
