extends: ../scenarios/small.yaml
name: x
phases:
  - name: baseline
    stop: -5
    parameters: {controller: {mode: impedance}}
