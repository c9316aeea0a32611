extends: ../scenarios/small.yaml
name: x
phases:
  - name: /tmp/phri-escape/abs
    parameters: {controller: {mode: impedance}}
