extends: ../scenarios/small.yaml
name: x
fmus:
  arm: {parameters: {substeps: 99999999999}}
