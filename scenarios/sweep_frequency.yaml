# yaml-language-server: $schema=sweep.schema.json
# How the method holds up across intentions: case 1's 50 mm sine at 0.5 to 4 rad/s, the network case 1 trained.
# python -m orchestrator sweep scenarios/sweep_frequency.yaml --out DIR
name: frequency
base: sweep_base.yaml
metric: force_reduction
grid:
  omega:
    targets:
      - "phases.predict.parameters.human.x_Hd_omega[1]"
      - "phases.baseline.parameters.human.x_Hd_omega[1]"
    values: [0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0]
