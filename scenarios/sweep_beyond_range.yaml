# yaml-language-server: $schema=sweep.schema.json
# Online adaptation beyond the training range for other people (issue 24): intentions past the ±80 mm that case 1's
# network was trained on, for people 4 x softer to 4 x stiffer, the network as trained (the default report) and
# adapted online (case `online`). At the paper's scale the person's law is a spring only for -0.1 < s < 0.214 m, so
# the intentions stay within 0.1 m; 2.5 rad/s keeps the intention's speed (at most 0.25 m/s) within the reference's
# 0.25 m/s limit. Run scenarios/case1.yaml first. python -m orchestrator sweep scenarios/sweep_beyond_range.yaml
name: beyond_range
base: generalisation/beyond_range.yaml
metric: cases.online.force_reduction
grid:
  stiffness_scale:
    targets: [phases.predict.parameters.human.stiffness_scale, phases.predict_online.parameters.human.stiffness_scale,
              phases.baseline.parameters.human.stiffness_scale]
    values: [0.25, 0.5, 2.0, 4.0]
  amplitude_m:
    targets: ["phases.predict.parameters.human.x_Hd_amplitude[1]",
              "phases.predict_online.parameters.human.x_Hd_amplitude[1]",
              "phases.baseline.parameters.human.x_Hd_amplitude[1]"]
    values: [0.09, 0.095, 0.1]
  omega_rad_s:
    targets: ["phases.predict.parameters.human.x_Hd_omega[1]", "phases.predict_online.parameters.human.x_Hd_omega[1]",
              "phases.baseline.parameters.human.x_Hd_omega[1]"]
    values: [1.0, 2.5]
