extends: ../scenarios/small.yaml
name: x
stop: 1.0e+308
