extends: ../scenarios/small.yaml
name: x
? [a, b]
: 1
