# yaml-language-server: $schema=../scenario.schema.json
# A moment that decides safety (issue 38): the person of person.yaml (300 N/m at rest, 1.5 kg, 10 N s/m, every
# sensing effect on) tenses their arm on the held-out reaches: the stiffness at rest ramps to three times its value,
# 900 N/m, from 8 s to 9 s. The robot keeps the network and the limb it trained (predict), identifies the limb online
# (predict_adapting: limb_memory 20 s, as shared.yaml), or is impedance-controlled (baseline); each meets the same
# event (phases' own events: the training runs see none; a phase of person.yaml given again is given whole). docs/orchestrator.md has the table of what each costs.
# python -m orchestrator scenarios/human_scale/stiffer.yaml
extends: person.yaml
name: human_scale_stiffer
description: the person's stiffness x3 within 1 s on the held-out reaches, with and without online adaptation
phases:  # an inherited phase is replaced whole: each is written out
  - name: predict
    network_from: fit
    events: [{from: 8.0, to: 9.0, ramp: {human.stiffness_at_rest: [300.0, 900.0]}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: intention}
  - name: baseline
    events: [{from: 8.0, to: 9.0, ramp: {human.stiffness_at_rest: [300.0, 900.0]}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: impedance}
  - name: predict_adapting
    network_from: fit
    events: [{from: 8.0, to: 9.0, ramp: {human.stiffness_at_rest: [300.0, 900.0]}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {limb_memory: 20.0, limb_dead_zone: 0.25}
      controller: {mode: intention}
