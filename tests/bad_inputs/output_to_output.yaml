name: x
step: 0.001
stop: 0.01
fmus:
  arm: {component: arm}
  human: {component: human}
connections:
  - arm.x[1] -> human.f[1]
