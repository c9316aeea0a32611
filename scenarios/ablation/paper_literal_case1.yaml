# yaml-language-server: $schema=../scenario.schema.json
# Ablation: the paper's literal training. One impedance run on the case-1 trajectory, the network on the paper's
# three inputs z = [f, x, x_dot], trained by gradient epochs (1000 at most, toward MSE 1e-8), then case 1.
extends: ../case1.yaml
name: ablation_paper_literal_case1
phases:
  - name: train
    kind: simulate
    runs:
      - name: paper_case1
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0], x_Hd_omega: [2.0, 1, 1, 1], x_Hd_phase: [0, 0, 0, 0]}}
  - name: fit
    kind: fit
    data: [train]
    inputs: {f: estimator.z_f, x: estimator.z_x, x_dot: estimator.z_x_dot}
    target: human.x_Hd
    nodes_per_input: 7
    width_scale: 1.0
    method: gradient
    epochs: 1000
    target_mse: 1.0e-8
    decimate: 5
