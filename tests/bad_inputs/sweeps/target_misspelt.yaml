name: target_misspelt
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  stop_time: {targets: [stpo], values: [0.3]}
