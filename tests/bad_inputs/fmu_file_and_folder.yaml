name: x
step: 0.001
stop: 0.01
fmus:
  arm: {path: fmus/file_and_folder.fmu}
connections: []
