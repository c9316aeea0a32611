# yaml-language-server: $schema=../scenario.schema.json
# A moment that decides safety (issue 38): the force sensor of person.yaml's robot drops out for 50 ms at 8 s on
# the held-out reaches: what the estimator and the controller read of the force is held at its last value over
# [8, 8.05) s, then the sensor is back. The robot keeps what it trained (predict), identifies the limb online
# (predict_adapting: limb_memory 20 s, as shared.yaml), or is impedance-controlled (baseline); each meets the same
# event. docs/orchestrator.md has the table of what each costs.
# python -m orchestrator scenarios/human_scale/dropout.yaml
extends: person.yaml
name: human_scale_dropout
description: a 50 ms force-sensor dropout on the held-out reaches, with and without online adaptation
phases:  # an inherited phase is replaced whole: each is written out
  - name: predict
    network_from: fit
    events: [{from: 8.0, to: 8.05, override: {"estimator.f[1]": hold, "estimator.f[2]": hold,
                                          "controller.f[1]": hold, "controller.f[2]": hold}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: intention}
  - name: baseline
    events: [{from: 8.0, to: 8.05, override: {"estimator.f[1]": hold, "estimator.f[2]": hold,
                                          "controller.f[1]": hold, "controller.f[2]": hold}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      controller: {mode: impedance}
  - name: predict_adapting
    network_from: fit
    events: [{from: 8.0, to: 8.05, override: {"estimator.f[1]": hold, "estimator.f[2]": hold,
                                          "controller.f[1]": hold, "controller.f[2]": hold}}]
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {limb_memory: 20.0, limb_dead_zone: 0.25}
      controller: {mode: intention}
