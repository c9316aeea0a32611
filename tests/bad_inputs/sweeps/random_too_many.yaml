name: many
base: ../../scenarios/small.yaml
metric: force_reduction
random:
  samples: 1000000000
  seed: 1
  parameters:
    k: {targets: fmus.controller.parameters.K, uniform: [10, 100]}
