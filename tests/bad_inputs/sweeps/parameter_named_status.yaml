name: status_column
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  status: {targets: [fmus.controller.parameters.K], values: [20.0, 30.0]}
