extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    network: corrupt_network.npz
    parameters: {controller: {mode: intention}}
