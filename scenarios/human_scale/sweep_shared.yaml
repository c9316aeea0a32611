# yaml-language-server: $schema=../sweep.schema.json
# A shared robot (issue 34): shared.yaml's robot, trained with the person of person.yaml (300 N/m, 1.5 kg,
# 10 N s/m), taken over by each corner of the population's box (stiffness at rest 150 and 600 N/m, mass 0.8 and
# 2.5 kg, damping 5 and 30 N s/m), adapting online; metrics from 10 s after the takeover. Each variant trains the
# robot with the same person (the same runs, the same fit), then hands it over: the person is set in every phase
# after the fit (the limb's mass in the arm's carried_mass too).
# python -m orchestrator sweep scenarios/human_scale/sweep_shared.yaml --out DIR --workers 2
name: shared
base: shared.yaml
metric: force_reduction
grid:
  stiffness_N_m:
    targets:
      - phases.predict.parameters.human.stiffness_at_rest
      - phases.baseline.parameters.human.stiffness_at_rest
      - phases.predict_sines.parameters.human.stiffness_at_rest
      - phases.baseline_sines.parameters.human.stiffness_at_rest
      - phases.unadapted.parameters.human.stiffness_at_rest
      - phases.unadapted_sines.parameters.human.stiffness_at_rest
    values: [150.0, 600.0]
  mass_kg:
    targets:
      - phases.predict.parameters.human.M_H
      - phases.baseline.parameters.human.M_H
      - phases.predict_sines.parameters.human.M_H
      - phases.baseline_sines.parameters.human.M_H
      - phases.unadapted.parameters.human.M_H
      - phases.unadapted_sines.parameters.human.M_H
      - phases.predict.parameters.arm.carried_mass
      - phases.baseline.parameters.arm.carried_mass
      - phases.predict_sines.parameters.arm.carried_mass
      - phases.baseline_sines.parameters.arm.carried_mass
      - phases.unadapted.parameters.arm.carried_mass
      - phases.unadapted_sines.parameters.arm.carried_mass
    values: [0.8, 2.5]
  damping_N_s_m:
    targets:
      - phases.predict.parameters.human.C_H
      - phases.baseline.parameters.human.C_H
      - phases.predict_sines.parameters.human.C_H
      - phases.baseline_sines.parameters.human.C_H
      - phases.unadapted.parameters.human.C_H
      - phases.unadapted_sines.parameters.human.C_H
    values: [5.0, 30.0]
