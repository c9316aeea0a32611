# yaml-language-server: $schema=../scenario.schema.json
# reach_sensed.yaml with the change that holds the force reduction through the encoders: the estimator's position
# between counts from the measured velocity, corrected toward the encoders' reading at 5 Hz (estimator parameter
# position_observer_bandwidth; components.estimation.PositionObserver). Measured: docs/real-robot.md.
extends: reach_sensed.yaml
name: human_scale_reach_sensed_observed
description: held-out reaches through a robot's sensors, the estimator's position observed between encoder counts
fmus:
  estimator: {parameters: {position_observer_bandwidth: 5.0}}
