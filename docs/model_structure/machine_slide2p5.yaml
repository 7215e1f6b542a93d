# One-factor variant of the 30 m machine for the model's third-round diagnosis
# (docs/model_structure.md): candidate 4, current-independent sliding friction 2.5x. Not a shipped machine.
name: slide2p5
extends: 30m
parameters:
  suspension_friction: {value: 3000.0, unit: 'N*m', source: estimated (hypothesis, docs/model_structure.md)}
