name: phases_unknown
base: ../../scenarios/small.yaml
metric: force_reduction
phases: [train, fit, predcit]
grid:
  K: {targets: [fmus.controller.parameters.K], values: [20.0]}
