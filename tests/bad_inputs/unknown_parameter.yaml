extends: ../scenarios/small.yaml
name: x
fmus:
  controller: {parameters: {Kp: 50.0}}
