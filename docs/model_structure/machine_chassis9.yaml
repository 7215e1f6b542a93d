# One-factor variant of the 30 m machine for the model's third round (docs/model_structure.md,
# the new structure): candidate 3, the chassis roll support 9x softer (roll mode about 0.5 Hz), twice the damping ratio. Not a shipped machine.
name: chassis9
extends: 30m
parameters:
  wheel_stiffness: {value: 50000.0, unit: N/m, source: estimated (hypothesis, docs/model_structure.md)}
  wheel_damping: {value: 13333.0, unit: N*s/m, source: estimated (hypothesis, docs/model_structure.md)}
