name: x
step: 0.001
stop: 0.01
fmus:
  arm: {component: arm}
  est: {component: estimator}
connections:
  - arm.x[1] -> est.inputs
