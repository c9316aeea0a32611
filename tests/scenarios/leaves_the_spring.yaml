# A run that fails inside an FMU while the master reads it: the human's intention (0.3 m at 6 rad/s) takes the arm out
# of the range where the paper's stiffness law is a spring, and the human cannot compute its force.
extends: small.yaml
name: leaves_the_spring
stop: 2.0
phases:
  - name: baseline
    parameters: {controller: {mode: impedance}, human: {x_Hd_amplitude: [0.3, 0, 0, 0], x_Hd_omega: [6.0, 1, 1, 1]}}
report: null
metrics: null
