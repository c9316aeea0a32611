extends: ../scenarios/small.yaml
name: x
record_every: 1000000000000
