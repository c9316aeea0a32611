# A run that fails inside an FMU: the controller refuses its mode at initialisation.
extends: small.yaml
name: bad_mode
phases:
  - name: baseline
    parameters: {controller: {mode: impedence}}
