# yaml-language-server: $schema=../scenario.schema.json
# Ablation: the project's setting with a slower reference filter on the estimate (300 rad/s instead of 500).
extends: ../case1.yaml
name: ablation_filter300_case1
fmus:
  controller: {parameters: {filter_omega: 300.0}}
