name: notmap
base: ../../scenarios/small.yaml
metric: force_reduction
random:
  samples: 3
  seed: 1
  parameters:
    k: [1, 2, 3]
