name: target_spelt_twice
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  a: {targets: ["phases.train.runs.a.parameters.human.x_Hd_omega[1]"], values: [2.0]}
  b: {targets: ["phases.train.runs.a.parameters.human.x_Hd_omega[01]"], values: [5.0]}
