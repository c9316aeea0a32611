extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    parameters:
      controller: {mode: intention}
      estimator: {network_file: ../../tests/bad_inputs/truncated_network.npz}
