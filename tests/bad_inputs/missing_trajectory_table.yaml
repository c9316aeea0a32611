extends: ../scenarios/small.yaml
name: x
fmus:
  human: {parameters: {trajectory: table, trajectory_file: no_such_intention.csv}}
