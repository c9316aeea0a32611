extends: ../scenarios/small.yaml
name: x
report:
  figures: {impedance_force: ../../phri-escape.png}
