# One-factor variant of the 30 m machine for the model's third-round diagnosis
# (docs/model_structure.md): candidate 6, the cab roll on its mounts under the roof GPS. Not a shipped machine.
name: cab
extends: 30m
parameters:
  cab_enabled: {value: true, unit: '-', source: estimated (hypothesis, docs/model_structure.md)}
