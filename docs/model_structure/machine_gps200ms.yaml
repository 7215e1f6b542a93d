# One-factor variant of the 30 m machine for the model's third-round diagnosis
# (docs/model_structure.md): candidate 6, GPS attitude latency 0.2 s instead of 0.1 s. Not a shipped machine.
name: gps200ms
extends: 30m
parameters:
  gps_latency: {value: 0.2, unit: 's', source: estimated (hypothesis, docs/model_structure.md)}
