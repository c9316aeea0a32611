name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/bad_crc.fmu}
connections: []
