name: x
step: 0.001
stop: 0.01
fmus:
  arm: {component: arm}
  human: {component: human}
connections:
  - arm.x[1] -> human.x[1]
  - arm.x[2] -> human.x[1]
