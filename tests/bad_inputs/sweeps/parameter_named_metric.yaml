name: metric_column
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  proposed.rms_force: {targets: [fmus.controller.parameters.K], values: [20.0, 30.0]}
