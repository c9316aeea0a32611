# yaml-language-server: $schema=../sweep.schema.json
# People as they vary (issue 34): 32 people drawn with a seed from the published ranges, stiffness at rest 150 to
# 600 N/m (log-uniform), mass 0.8 to 2.5 kg, damping 5 to 30 N s/m (Mussa-Ivaldi, Hogan, Bizzi 1985; Tsuji et al.
# 1995), each trained with the robot on their own data, every sensing effect on, then on the held-out reaches and
# sines against impedance control with the same sensing (person_today.yaml). The mass is the limb's and the arm's carried_mass.
# python -m orchestrator sweep scenarios/human_scale/sweep_population_today.yaml --out DIR --workers 2
name: population_today
base: person_today.yaml
metric: force_reduction
random:
  samples: 32
  seed: 34
  parameters:
    stiffness_N_m: {targets: [fmus.human.parameters.stiffness_at_rest], loguniform: [150.0, 600.0]}
    mass_kg: {targets: [fmus.human.parameters.M_H, fmus.arm.parameters.carried_mass], uniform: [0.8, 2.5]}
    damping_N_s_m: {targets: [fmus.human.parameters.C_H], uniform: [5.0, 30.0]}
