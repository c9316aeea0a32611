extends: ../scenarios/small.yaml
name: x
phases:
  - name: "tr\0ain"
    parameters: {controller: {mode: impedance}}
