name: ../phri-escape
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  k: {targets: fmus.controller.parameters.K, values: [40, 50]}
