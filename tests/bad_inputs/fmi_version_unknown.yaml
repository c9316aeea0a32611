extends: ../scenarios/small.yaml
name: x
fmus:
  arm: {fmi: 4}
