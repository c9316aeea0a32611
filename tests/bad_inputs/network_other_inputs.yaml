extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    parameters:
      controller: {mode: intention}
      estimator: {network_file: NETWORK_FX, inputs: "f,x,x_dot"}
