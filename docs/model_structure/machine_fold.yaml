# One-factor variant of the 30 m machine for the model's third round (docs/model_structure.md,
# the new structure): candidate 5, a wing fold mode on the hinge cylinders' oil (two thirds of the wing's mass at 7 m on the flex spring, 0.6 Hz, zeta 0.2). Not a shipped machine.
name: fold
extends: 30m
parameters:
  wing_flex_modal_mass: {value: 240.0, unit: kg, source: estimated (hypothesis, docs/model_structure.md)}
  wing_flex_point: {value: 7.0, unit: m, source: estimated (hypothesis, docs/model_structure.md)}
  wing_flex_frequency: {value: 0.6, unit: Hz, source: estimated (hypothesis, docs/model_structure.md)}
  wing_flex_damping_ratio: {value: 0.2, unit: '-', source: estimated (hypothesis, docs/model_structure.md)}
