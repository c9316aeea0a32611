name: beyond_floats
base: ../../scenarios/small.yaml
metric: force_reduction
random:
  samples: 3
  seed: 1
  parameters:
    K: {targets: [fmus.controller.parameters.K], uniform: [-1.0e+308, 1.0e+308]}
