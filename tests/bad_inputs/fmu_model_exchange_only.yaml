name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/model_exchange_only.fmu, run_as: co-simulation}
connections: []
