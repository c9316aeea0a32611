extends: ../scenarios/small.yaml
name: "."
