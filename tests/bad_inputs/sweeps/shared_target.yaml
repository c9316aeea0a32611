name: shared_target
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  K: {targets: [fmus.controller.parameters.K], values: [20.0, 30.0]}
  K_again: {targets: [fmus.controller.parameters.K], values: [40.0]}
