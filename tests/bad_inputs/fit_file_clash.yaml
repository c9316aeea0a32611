extends: ../scenarios/small.yaml
name: x
phases:
  - {name: fit, kind: fit, data: [train], inputs: {f: estimator.z_f, x: estimator.z_x}, target: human.x_Hd}
  - {name: metrics, kind: fit, data: [train], inputs: {f: estimator.z_f, x: estimator.z_x}, target: human.x_Hd}
