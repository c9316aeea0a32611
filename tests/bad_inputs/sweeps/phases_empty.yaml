name: phases_empty
base: ../../scenarios/small.yaml
metric: force_reduction
phases: []
grid:
  K: {targets: [fmus.controller.parameters.K], values: [20.0]}
