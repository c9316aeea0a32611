name: empty
base: ../../scenarios/small.yaml
metric: force_reduction
random:
  samples: 3
  seed: 1
  parameters:
    mode: {targets: fmus.controller.parameters.K, choice: []}
