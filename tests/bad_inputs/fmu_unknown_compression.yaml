name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/unknown_compression.fmu}
connections: []
