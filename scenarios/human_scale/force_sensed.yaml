# yaml-language-server: $schema=../scenario.schema.json
# reach_sensed.yaml with exact joint angles: the force sensor's effects only (noise σ 0.05 N, 500 Hz, 2 ms), the
# base of ../sweep_sensing.yaml. The 2^16-count encoders alone cost most of the force reduction, through the
# estimator (reach_sensed.yaml); reach_sensed_observed.yaml holds them (docs/real-robot.md).
extends: reach_sensed.yaml
name: human_scale_force_sensed
description: held-out reaches of a human-scale person through a real force sensor, the joints exact
fmus:
  sensor: {parameters: {encoder_counts: 0}}
