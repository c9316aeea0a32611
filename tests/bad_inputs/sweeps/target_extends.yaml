name: target_extends
base: ../../scenarios/small.yaml
metric: force_reduction
grid:
  system: {targets: [extends], values: [other.yaml]}
