extends: ../scenarios/small.yaml
name: x
metrics:
  safety: {max_force: -1}
