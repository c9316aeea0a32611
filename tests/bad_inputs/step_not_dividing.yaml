extends: ../scenarios/small.yaml
name: x
step: 0.003
