name: escape
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  ../../../phri-escape: {targets: fmus.controller.parameters.K, values: [40, 50]}
