# One-factor variant of the 30 m machine for the model's third round (docs/model_structure.md,
# the new structure): candidate 3, the chassis roll support (tyres in series with air bags) 4x softer, the same damping ratio. Not a shipped machine.
name: chassis4
extends: 30m
parameters:
  wheel_stiffness: {value: 112500.0, unit: N/m, source: estimated (hypothesis, docs/model_structure.md)}
  wheel_damping: {value: 10000.0, unit: N*s/m, source: estimated (hypothesis, docs/model_structure.md)}
