extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    network: absent.npz
    parameters: {controller: {mode: intention}}
