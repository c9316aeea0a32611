# yaml-language-server: $schema=sweep.schema.json
# How the method holds up to a real force sensor: the human-scale reaches of human_scale/force_sensed.yaml (the
# limb's mass carried by the arm; a 500 Hz force sensor; exact joint angles) over the force noise σ and the delay
# between sensing and use (whole 1 ms samples). Each variant trains, identifies the limb and runs both controllers.
# python -m orchestrator sweep scenarios/sweep_sensing.yaml --out DIR
name: sensing
base: human_scale/force_sensed.yaml
metric: force_reduction
grid:
  noise_N:
    targets: [fmus.sensor.parameters.force_noise_std]
    values: [0.0, 0.05, 0.1, 0.2]
  delay_ms:
    targets: [fmus.sensor.parameters.delay_steps]
    values: [0, 2, 5]
