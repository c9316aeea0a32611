name: x
step: 0.001
stop: 0.01
fmus:
  a: {path: fmus/model_exchange_only3.fmu, solver: {method: euler, step: 0.0003}}
connections: []
