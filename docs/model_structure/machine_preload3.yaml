# One-factor variant of the 30 m machine for the model's third round (docs/model_structure.md,
# the new structure): centring springs with a 3 kN*m preload. Not a shipped machine.
name: preload3
extends: 30m
parameters:
  centering_preload: {value: 3000.0, unit: N*m, source: estimated (hypothesis, docs/model_structure.md)}
