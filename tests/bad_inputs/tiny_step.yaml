extends: ../scenarios/small.yaml
name: x
step: 1.0e-12
stop: 20.0
