extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    network: fmus
    parameters: {controller: {mode: intention}}
