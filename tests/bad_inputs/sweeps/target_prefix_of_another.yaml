name: target_prefix
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  stop_s: {targets: [stop], values: [0.4]}
  typo: {targets: [sto], values: [0.3]}
