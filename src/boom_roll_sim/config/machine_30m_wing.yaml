# The 30 m machine with the third round's suspension structure, identified with the wing raise figures weighted first (identify --weight wing=5).
# One plant of the bracket (docs/model.md, the bracket; docs/model_round3.md): every value not listed is 30m's.
name: 30m_wing
extends: 30m
parameters:
  wheel_stiffness: {value: 430100.0, unit: N/m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  wheel_damping: {value: 8374.0, unit: N*s/m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  centering_stiffness: {value: 140300.0, unit: N*m/rad, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  centering_preload: {value: 1133.0, unit: N*m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  suspension_friction: {value: 633.6, unit: N*m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  damper_lever_arm: {value: 1.416, unit: m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  mr_yield_fraction_0A: {value: 0.8471, unit: '-', source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  mr_yield_fraction_2A: {value: 0.3813, unit: '-', source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  mr_preyield_displacement: {value: 0.00121, unit: m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  friction_breakaway: {value: 633.6, unit: N*m, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  bristle_stiffness: {value: 8332000.0, unit: N*m/rad, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  wing_flex_frequency: {value: 1.0, unit: Hz, source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
  wing_flex_damping_ratio: {value: 0.01778, unit: '-', source: identified (boom_roll_sim.identify over the third round structure, --weight wing=5, objective 29.371, 442 evaluations in docs/model_round3/identify_cache_30m_wing.json; docs/model_round3.md)}
