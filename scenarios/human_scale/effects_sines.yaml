# yaml-language-server: $schema=../scenario.schema.json
# Issue 24, criterion 3: the human-scale person on a held-out sum of sines, 0.12 m at 0.41 Hz and 0.04 m at 0.81 Hz
# (no training run has these), with the sensors off, all on (force noise σ 0.05 N, a 500 Hz force sensor, 2^16-count
# encoders, 2 ms between sensing and use) and each effect alone. For each: the impedance baseline with the same
# sensing, the method as the paper gives it (`unchanged_*`), and with the estimator's position observed between
# encoder counts at 5 Hz (`observed_*`, the change that holds the encoders; docs/real-robot.md). With every
# effect off the sensor passes what it measures through bit for bit (tests/test_sensor.py).
# python -m orchestrator scenarios/human_scale/effects_sines.yaml
extends: reach_sensed.yaml
name: human_scale_effects_sines
description: sensing effects one at a time and together on a held-out sum of sines, 0.12 m at 0.41 Hz and 0.04 m at 0.81 Hz
phases:
  - name: baseline_off
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      controller: {mode: impedance}
  - name: unchanged_off
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: observed_off
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
  - name: baseline
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 500.0, encoder_counts: 65536, delay_steps: 2}
      controller: {mode: impedance}
  - name: unchanged_all
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 500.0, encoder_counts: 65536, delay_steps: 2}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: predict
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 500.0, encoder_counts: 65536, delay_steps: 2}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
  - name: baseline_noise
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      controller: {mode: impedance}
  - name: unchanged_noise
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: observed_noise
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.05, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
  - name: baseline_bandwidth
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 500.0, encoder_counts: 0, delay_steps: 0}
      controller: {mode: impedance}
  - name: unchanged_bandwidth
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 500.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: observed_bandwidth
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 500.0, encoder_counts: 0, delay_steps: 0}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
  - name: baseline_encoders
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 65536, delay_steps: 0}
      controller: {mode: impedance}
  - name: unchanged_encoders
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 65536, delay_steps: 0}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: observed_encoders
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 65536, delay_steps: 0}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
  - name: baseline_delay
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 2}
      controller: {mode: impedance}
  - name: unchanged_delay
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 2}
      estimator: {position_observer_bandwidth: 0.0}
      controller: {mode: intention}
  - name: observed_delay
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0]}
      sensor: {force_noise_std: 0.0, force_bandwidth: 0.0, encoder_counts: 0, delay_steps: 2}
      estimator: {position_observer_bandwidth: 5.0}
      controller: {mode: intention}
metrics:
  omega: 2.6   # rad/s: the dominant term's
report:
  impedance: baseline   # every effect on
  proposed: predict    # every effect on, the position observed
  cases:
    unchanged_off: {impedance: baseline_off, proposed: unchanged_off}
    observed_off: {impedance: baseline_off, proposed: observed_off}
    unchanged_all: {impedance: baseline, proposed: unchanged_all}
    unchanged_noise: {impedance: baseline_noise, proposed: unchanged_noise}
    observed_noise: {impedance: baseline_noise, proposed: observed_noise}
    unchanged_bandwidth: {impedance: baseline_bandwidth, proposed: unchanged_bandwidth}
    observed_bandwidth: {impedance: baseline_bandwidth, proposed: observed_bandwidth}
    unchanged_encoders: {impedance: baseline_encoders, proposed: unchanged_encoders}
    observed_encoders: {impedance: baseline_encoders, proposed: observed_encoders}
    unchanged_delay: {impedance: baseline_delay, proposed: unchanged_delay}
    observed_delay: {impedance: baseline_delay, proposed: observed_delay}
