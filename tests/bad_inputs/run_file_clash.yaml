extends: ../scenarios/small.yaml
name: x
phases:
  - {name: train, runs: [{name: a}, {name: b}]}
  - {name: train-a}
