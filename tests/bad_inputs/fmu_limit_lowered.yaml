name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/fmi1.fmu}
connections: []
limits: {max_fmu_bytes: 1000}
