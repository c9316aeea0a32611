# yaml-language-server: $schema=scenario.schema.json
# The paper's case 2 (case2.yaml) with every component an FMI 3.0 FMU (python -m fmus build --fmi 3); the same
# metrics as case2.yaml to every printed digit (tests/test_fmi3_fmus.py holds it).
extends: case2.yaml
name: case2_fmi3
description: the paper's case 2 with the FMI 3.0 FMUs
fmus:
  arm: {fmi: 3}
  human: {fmi: 3}
  estimator: {fmi: 3}
  controller: {fmi: 3}
