# The 30 m machine with its roll stops moved out to +-10 deg, for the model's third-round diagnosis
# (docs/model_structure.md): the 3.5 deg / 4 s sine without stop contacts. Not a shipped machine.
name: stops10
extends: 30m
parameters:
  roll_stop_angle: {value: 0.174533, unit: rad, source: estimated (hypothesis, docs/model_structure.md)}
