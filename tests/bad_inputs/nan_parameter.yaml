extends: ../scenarios/small.yaml
name: x
fmus:
  controller: {parameters: {K: .nan}}
