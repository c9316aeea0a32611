# yaml-language-server: $schema=sweep.schema.json
# The identified-limb estimator across limbs with inertia and damping: M_H 0.02 to 0.1 kg × C_H 0.1 to 1 N s/m, each
# limb trained once and then following case 1's and case 2's intentions. Targets (issue 14): force reduction ≥ 0.90
# against the impedance baseline on the same limb, |lag| ≤ 2°, on both trajectories.
# python -m orchestrator sweep scenarios/sweep_full_limb.yaml --out DIR
name: full_limb
base: sweep_full_limb_base.yaml
metric: force_reduction
grid:
  M_H:
    targets: [fmus.human.parameters.M_H]
    values: [0.02, 0.05, 0.1]
  C_H:
    targets: [fmus.human.parameters.C_H]
    values: [0.1, 0.3, 1.0]
