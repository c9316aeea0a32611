name: negative
base: ../../scenarios/small.yaml
metric: force_reduction
random:
  samples: 3
  seed: 1
  parameters:
    k: {targets: fmus.controller.parameters.K, loguniform: [-1, 10]}
