name: phases_without_fit
base: ../../scenarios/small.yaml
metric: force_reduction
phases: [predict, baseline]
grid:
  K: {targets: [fmus.controller.parameters.K], values: [20.0]}
