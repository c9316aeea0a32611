name: index
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  q: {targets: "fmus.arm.parameters.q0[abc]", values: [0.5, 0.6]}
