extends: ../scenarios/small.yaml
name: x
stpo: 1.0
