extends: ../scenarios/small.yaml
name: x
fmus:
  estimator: {parameters: {adapt_gain: -5.0}}
