# yaml-language-server: $schema=../scenario.schema.json
# Ablation: the project's network (inputs f, x; 11 x 11 grid; least squares) trained on the paper's single run.
extends: ../case1.yaml
name: ablation_one_run_case1
phases:
  - name: train
    kind: simulate
    runs:
      - name: paper_case1
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}}
