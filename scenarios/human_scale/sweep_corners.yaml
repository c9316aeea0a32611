# yaml-language-server: $schema=../sweep.schema.json
# The corners of the population's box (issue 34): each of the eight combinations of the ranges' ends, stiffness at
# rest 150 and 600 N/m, mass 0.8 and 2.5 kg, damping 5 and 30 N s/m, each trained on their own data (person.yaml).
# python -m orchestrator sweep scenarios/human_scale/sweep_corners.yaml --out DIR --workers 2
name: corners
base: person.yaml
metric: force_reduction
grid:
  stiffness_N_m: {targets: [fmus.human.parameters.stiffness_at_rest], values: [150.0, 600.0]}
  mass_kg: {targets: [fmus.human.parameters.M_H, fmus.arm.parameters.carried_mass], values: [0.8, 2.5]}
  damping_N_s_m: {targets: [fmus.human.parameters.C_H], values: [5.0, 30.0]}
