# One-factor variant of the 30 m machine for the model's third round (docs/model_structure.md,
# the new structure): the LuGre bristles 20x stiffer and a 15 kN*m breakaway (a stiff stiction). Not a shipped machine.
name: bristle20
extends: 30m
parameters:
  bristle_stiffness: {value: 8088000.0, unit: N*m/rad, source: estimated (hypothesis, docs/model_structure.md)}
  friction_breakaway: {value: 15000.0, unit: N*m, source: estimated (hypothesis, docs/model_structure.md)}
