# The 30 m machine without its amplitude-dependent terms, for the model's third-round diagnosis
# (docs/model_structure.md): no suspension friction, the MR damper as its table's linear rate.
# What remains is the linear boom mode (centring spring + gravity, viscous damping). Not a shipped machine.
name: linear
extends: 30m
parameters:
  friction_model: {value: tanh, unit: '-', source: estimated (hypothesis, docs/model_structure.md)}
  suspension_friction: {value: 0.0, unit: 'N*m', source: estimated (hypothesis, docs/model_structure.md)}
  mr_model: {value: linear, unit: '-', source: estimated (hypothesis, docs/model_structure.md)}
