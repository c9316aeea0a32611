# yaml-language-server: $schema=../scenario.schema.json
# A moment that decides safety (issue 38): the person of person.yaml (300 N/m at rest, 1.5 kg, 10 N s/m, every
# sensing effect on) changes what they intend: on the held-out sines, at 8 s they switch to the held-out reaches,
# begun afresh where they switch (the first pause at the first target) and moved into over the human's
# switch_blend, 0.5 s (a minimum-jerk blend: the intention, its velocity and its acceleration without a step). The
# robot keeps the network and the limb it trained (predict), identifies the limb online (predict_adapting:
# limb_memory 20 s, as shared.yaml), or is impedance-controlled (baseline); each meets the same event (phases' own
# events: the training runs see none). docs/orchestrator.md has the table of what each costs.
# python -m orchestrator scenarios/human_scale/switching.yaml
extends: person.yaml
name: human_scale_switching
description: the person's intention switches from sines to reaches at 8 s, with and without online adaptation
phases:  # an inherited phase is replaced whole: each is written out
  - name: predict
    network_from: fit
    events: [{at: 8.0, set: {human.trajectory: reaches}}]
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0, switch_blend: 0.5}
      controller: {mode: intention}
  - name: baseline
    events: [{at: 8.0, set: {human.trajectory: reaches}}]
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0, switch_blend: 0.5}
      controller: {mode: impedance}
  - name: predict_adapting
    network_from: fit
    events: [{at: 8.0, set: {human.trajectory: reaches}}]
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0, switch_blend: 0.5}
      estimator: {limb_memory: 20.0, limb_dead_zone: 0.25}
      controller: {mode: intention}
