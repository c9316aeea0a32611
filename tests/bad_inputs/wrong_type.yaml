extends: ../scenarios/small.yaml
name: x
step: fast
