name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/too_many_entries.fmu}
connections: []
limits: {max_fmu_entries: 10}
