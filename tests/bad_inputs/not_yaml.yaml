name: x
step: [0.001
