name: x
step: 0.001
stop: 0.01
fmus:
  a: {path: fmus/array_huge3.fmu}
connections: []
