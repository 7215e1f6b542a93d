# One-factor variant of the 30 m machine for the model's third-round diagnosis
# (docs/model_structure.md): candidate 1, 10x the centring stiffness. Not a shipped machine.
name: k10
extends: 30m
parameters:
  centering_stiffness: {value: 250000.0, unit: 'N*m/rad', source: estimated (hypothesis, docs/model_structure.md)}
