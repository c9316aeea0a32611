extends: ../scenarios/small.yaml
name: x
limits: {max_stepz: 5}
