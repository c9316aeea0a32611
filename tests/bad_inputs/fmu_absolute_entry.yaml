name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/absolute_entry.fmu}
connections: []
