name: huge
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  a: {targets: fmus.controller.parameters.K, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  b: {targets: fmus.controller.parameters.gamma, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  c: {targets: fmus.controller.parameters.M_d, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  d: {targets: fmus.controller.parameters.C_d, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  e: {targets: fmus.controller.parameters.G_d, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
  f: {targets: fmus.controller.parameters.filter_omega, values: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]}
