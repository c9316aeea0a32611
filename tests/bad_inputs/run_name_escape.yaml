extends: ../scenarios/small.yaml
name: x
phases:
  - name: train
    runs:
      - name: x/../../../phri-escape
        parameters: {human: {x_Hd_amplitude: [0.05, 0, 0, 0]}}
