# yaml-language-server: $schema=../scenario.schema.json
# The robot's gains for a person they were not tuned for (issue 34): the population's stiffest, heaviest, least
# damped corner (600 N/m, 2.5 kg, 5 N s/m), trained on their own data, every sensing
# effect on, on the held-out reaches and sines against impedance control. Each phase is one way to meet the person:
# - today: the gains tuned for the 300 N/m person (system.yaml: reference filter 500 rad/s, K = 200 N s/m,
#   γ = 20 1/s, the reference at most 1 m/s and 20 m/s²), no lead;
# - filter_from_K: the reference filter's bandwidth derived from the identified stiffness, ω_f = 500 rad/s ×
#   K̂_H/300 N/m (1000 rad/s here), so that K_H × the filter's lag 2ζ/ω_f stays the tuned person's;
# - tracking_from_K: the tracking gains derived alike, K and γ × K̂_H/300 N/m (400 N s/m, 40 1/s);
# - lead: today's gains, the estimate led by the robot's lags (lead_time 5.7 ms, person.yaml);
# - predict (person.yaml): the lead, and the reference's acceleration bounded at 5 m/s² for the start.
# python -m orchestrator scenarios/human_scale/gains.yaml
extends: person.yaml
name: human_scale_gains
description: the robot's gains for the population's stiffest, heaviest, least damped person, fixed and derived
fmus:
  human: {parameters: {stiffness_at_rest: 600.0, M_H: 2.5, C_H: 5.0}}
  arm: {parameters: {carried_mass: 2.5}}
phases:
  - name: today
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0}
  - name: today_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0}
  - name: filter_from_K
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0, filter_omega: 1000.0}
  - name: filter_from_K_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0, filter_omega: 1000.0}
  - name: tracking_from_K
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0, K: 400.0, gamma: 40.0}
  - name: tracking_from_K_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      estimator: {lead_time: 0.0}
      controller: {mode: intention, max_reference_acceleration: 20.0, K: 400.0, gamma: 40.0}
  - name: lead
    network_from: fit
    parameters:
      human: {trajectory: reaches, reach_count: 4, reach_targets: [-0.05, 0.1, -0.05, 0.1], reach_durations: [0.8, 1.5, 1.1, 1.3],
              reach_pauses: [0.5, 1.0, 0.7, 0.9], engage_time: 0.0}
      estimator: {lead_time: 0.0057}
      controller: {mode: intention, max_reference_acceleration: 20.0}
  - name: lead_sines
    network_from: fit
    parameters:
      human: {trajectory: sines, x_Hd_amplitude: [0.12, 0.04, 0, 0], x_Hd_omega: [2.6, 5.1, 1, 1], x_Hd_phase: [0, 0.7, 0, 0],
              engage_time: 0.0}
      estimator: {lead_time: 0.0057}
      controller: {mode: intention, max_reference_acceleration: 20.0}
report:
  cases:
    sines: {impedance: baseline_sines, proposed: predict_sines}
    today: {impedance: baseline, proposed: today}
    today_sines: {impedance: baseline_sines, proposed: today_sines}
    filter_from_K: {impedance: baseline, proposed: filter_from_K}
    filter_from_K_sines: {impedance: baseline_sines, proposed: filter_from_K_sines}
    tracking_from_K: {impedance: baseline, proposed: tracking_from_K}
    tracking_from_K_sines: {impedance: baseline_sines, proposed: tracking_from_K_sines}
    lead: {impedance: baseline, proposed: lead}
    lead_sines: {impedance: baseline_sines, proposed: lead_sines}
