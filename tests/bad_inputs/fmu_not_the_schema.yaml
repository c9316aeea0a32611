name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/not_the_schema.fmu}
connections: []
