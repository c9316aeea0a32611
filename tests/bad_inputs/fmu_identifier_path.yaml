name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/identifier_path.fmu}
connections: []
