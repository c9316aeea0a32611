extends: ../scenarios/small.yaml
name: x
metrics: {window: [30.0, 40.0]}
