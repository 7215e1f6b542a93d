# One-factor variant of the 30 m machine for the model's third-round diagnosis
# (docs/model_structure.md): candidate 1, 4x the centring stiffness. Not a shipped machine.
name: k4
extends: 30m
parameters:
  centering_stiffness: {value: 100000.0, unit: 'N*m/rad', source: estimated (hypothesis, docs/model_structure.md)}
