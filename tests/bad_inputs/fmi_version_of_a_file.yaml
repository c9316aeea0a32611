extends: ../scenarios/small.yaml
name: x
fmus:
  arm: {path: ../../scenarios/missing.fmu, fmi: 3}
