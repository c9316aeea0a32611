extends: ../scenarios/small.yaml
name: x
report:
  impedance: baseline
  proposed: predict
  cases:
    online: {impedance: baseline, proposed: predict_onlien}
