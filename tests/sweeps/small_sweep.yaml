# A small sweep for the tests: the small scenario's predicting phase with two gains and a broken mode.
name: small_sweep
base: ../scenarios/small.yaml
metric: force_reduction
grid:
  K:
    targets: [fmus.controller.parameters.K]
    values: [30.0, 50.0]
  mode:
    targets: [phases.predict.parameters.controller.mode]
    values: [intention, bogus]
