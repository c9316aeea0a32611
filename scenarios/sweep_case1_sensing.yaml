# yaml-language-server: $schema=sweep.schema.json
# The paper's case 1 through a robot's sensors (issue 24): case1_sensed.yaml with each effect off or on (force noise
# σ 0.05 N, a 500 Hz force sensor, 2^16-count encoders, 2 ms between sensing and use), and the estimator's position
# read as it is or observed between counts (5 Hz). Each variant trains case 1's network on what its sensors give,
# then runs the proposed method and the impedance baseline through the same sensors. The adaptive law is left out
# (see case1_sensed.yaml). python -m orchestrator sweep scenarios/sweep_case1_sensing.yaml --out DIR
name: case1_sensing
base: case1_sensed.yaml
metric: force_reduction
phases: [train, fit, predict, baseline]
grid:
  noise_N:
    targets: [fmus.sensor.parameters.force_noise_std]
    values: [0.0, 0.05]
  bandwidth_Hz:
    targets: [fmus.sensor.parameters.force_bandwidth]
    values: [0.0, 500.0]
  counts_per_rev:
    targets: [fmus.sensor.parameters.encoder_counts]
    values: [0, 65536]
  delay_ms:
    targets: [fmus.sensor.parameters.delay_steps]
    values: [0, 2]
  observer_Hz:
    targets: [fmus.estimator.parameters.position_observer_bandwidth]
    values: [0.0, 5.0]
