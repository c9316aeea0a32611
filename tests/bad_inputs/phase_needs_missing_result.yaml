extends: ../scenarios/small.yaml
name: x
phases:
  - name: predict
    network_from: fitt
