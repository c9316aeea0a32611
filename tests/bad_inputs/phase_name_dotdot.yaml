extends: ../scenarios/small.yaml
name: x
phases:
  - name: ../../../phri-escape
    parameters: {controller: {mode: impedance}}
