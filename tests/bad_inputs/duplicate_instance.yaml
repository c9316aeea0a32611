name: x
step: 0.001
stop: 1
fmus:
  arm: {component: arm}
  arm: {component: human}
connections: []
