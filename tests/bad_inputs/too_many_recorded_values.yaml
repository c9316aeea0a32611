extends: ../scenarios/small.yaml
name: x
stop: 400.0
record_every: 1
limits: {max_recorded_values: 1000}
