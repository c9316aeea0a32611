extends: ../scenarios/small.yaml
name: x
report:
  figures: {impedance_force: a.png, impedance_trajectory: a.png}
