# yaml-language-server: $schema=../scenario.schema.json
# Ablation: the project's seven training runs, but the paper's three inputs z = [f, x, x_dot] (7 x 7 x 7 grid).
extends: ../case2.yaml
name: ablation_all_inputs_case2
fmus:
  estimator: {parameters: {inputs: "f,x,x_dot"}}
phases:
  - name: fit
    kind: fit
    data: [train]
    inputs: {f: estimator.z_f, x: estimator.z_x, x_dot: estimator.z_x_dot}
    target: human.x_Hd
    nodes_per_input: 7
    width_scale: 0.8
    method: least_squares
    ridge: 1.0e-10
    decimate: 5
