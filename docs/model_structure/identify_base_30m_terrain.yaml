# The 30 m machine with the third round's suspension structure, identified with the terrain figures weighted first (identify --weight terrain=5).
# One plant of the bracket (docs/model.md, the bracket; docs/model_structure.md): every value not listed is 30m's.
name: 30m_terrain
extends: 30m
parameters:
  wheel_stiffness: {value: 450000.0, unit: N/m, source: estimated (per side, tyres in series with air bags, both axles)}
  wheel_damping: {value: 20000.0, unit: N*s/m, source: estimated (per side, air-bag dampers + tyres, about 0.25 of critical in roll)}
  centering_stiffness: {value: 25000.0, unit: N*m/rad, source: calibrated (boom mode 0.14 Hz with gravity, rate/angle ratio of the real wing raise; 82 % of parallel on a slope; docs/model.md)}
  centering_preload: {value: 0.0, unit: N*m, source: estimated (0 = off, centring springs without preload; a preload makes them push back with at least this torque off centre, docs/model_structure.md)}
  suspension_friction: {value: 1200.0, unit: N*m, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  damper_lever_arm: {value: 1.488, unit: m, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  mr_yield_fraction_0A: {value: 0.7653, unit: '-', source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  mr_yield_fraction_2A: {value: 0.907, unit: '-', source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  mr_preyield_displacement: {value: 0.002206, unit: m, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  friction_breakaway: {value: 6029.0, unit: N*m, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  bristle_stiffness: {value: 404400.0, unit: N*m/rad, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  wing_flex_frequency: {value: 1.0, unit: Hz, source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
  wing_flex_damping_ratio: {value: 0.01, unit: '-', source: identified (boom_roll_sim.identify run 4, sliding friction bounded to keep the static dead band inside the stops, Cauchy objective 7.53 over all field figures but the two terrain boom roll rates, 64 evaluations, docs/model.md)}
