# yaml-language-server: $schema=scenario.schema.json
# The paper's case 1 (case1.yaml) with every component an FMI 3.0 FMU (python -m fmus build --fmi 3): vectors are
# arrays, whose elements the connections name as in FMI 2.0 (arm.x[1] -> human.x[1]). The same slave code, so the
# same metrics to every printed digit (tests/test_fmi3_fmus.py holds it).
extends: case1.yaml
name: case1_fmi3
description: the paper's case 1 with the FMI 3.0 FMUs
fmus:
  arm: {fmi: 3}
  human: {fmi: 3}
  estimator: {fmi: 3}
  controller: {fmi: 3}
