extends: ../scenarios/small.yaml
name: x
fmus:
  controller: {parameters: {max_reference_speed: -1.0}}
