# yaml-language-server: $schema=sweep.schema.json
# How the method holds up across people: the human's stiffness law scaled from 0.25x to 4x, the network trained
# at 1x (case 1's), the intention case 1's. python -m orchestrator sweep scenarios/sweep_stiffness.yaml --out DIR
name: stiffness
base: sweep_base.yaml
metric: force_reduction
grid:
  stiffness_scale:
    targets: [phases.predict.parameters.human.stiffness_scale, phases.baseline.parameters.human.stiffness_scale]
    values: [0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0]
