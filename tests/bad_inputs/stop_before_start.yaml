extends: ../scenarios/small.yaml
name: x
start: 1.0
stop: 0.5
