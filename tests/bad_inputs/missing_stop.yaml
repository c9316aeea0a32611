name: x
step: 0.001
fmus: {arm: {component: arm}}
connections: []
