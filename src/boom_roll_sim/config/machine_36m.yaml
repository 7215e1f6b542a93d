# 36 m boom on the same chassis (the study's 2D model size); wing values scaled from 30 m, rear-view roll-plane model.
# Every value: unit (checked by boom_roll_sim.machine) and source:
#   measured   - a figure in docs/field_figures.md
#   estimated  - engineering estimate for a machine of this class (no measurement given)
#   calibrated - set so the stationary wing raise at 0 A matches docs/field_figures.md (docs/model.md)
#   derived    - follows from other values
# Coordinates and equations: docs/model.md.
name: 36m
parameters:
  # --- chassis ---
  track_width: {value: 3.0, unit: m, source: measured (docs/field_figures.md 3 m tread)}
  wheelbase: {value: 4.0, unit: m, source: estimated (front/rear axle ground heights are averaged)}
  roll_axis_height: {value: 0.7, unit: m, source: estimated (axle height; chassis roll axis)}
  chassis_mass: {value: 9000.0, unit: kg, source: estimated (sprung mass incl. tank half full)}
  chassis_roll_inertia: {value: 9000.0, unit: kg*m^2, source: estimated (about the chassis CG)}
  chassis_cg_height: {value: 0.8, unit: m, source: estimated (above the roll axis)}
  wheel_stiffness: {value: 450000.0, unit: N/m, source: estimated (per side, tyres in series with air bags, both axles)}
  wheel_damping: {value: 20000.0, unit: N*s/m, source: estimated (per side, air-bag dampers + tyres, about 0.25 of critical in roll)}
  travel_speed_default: {value: 0.0, unit: m/s, source: estimated (stationary unless the scenario drives)}
  # --- boom suspension (effective pendulum pivot P of the twin-link suspension) ---
  pivot_height: {value: 1.2, unit: m, source: estimated (P above the roll axis, on the center frame)}
  center_mass: {value: 700.0, unit: kg, source: estimated (center section + suspension frame)}
  center_cg_below_pivot: {value: 0.45, unit: m, source: estimated (as the 30 m machine, instantaneous centre about 0.4 m above the boom CG)}
  center_inertia: {value: 800.0, unit: kg*m^2, source: estimated (about its own CG)}
  centering_stiffness: {value: 25000.0, unit: N*m/rad, source: calibrated (on the 30 m machine, kept)}
  centering_preload: {value: 0.0, unit: N*m, source: estimated (0 = off, centring springs without preload; a preload makes them push back with at least this torque off centre, docs/model_structure.md)}
  centering_preload_play: {value: 0.001, unit: rad, source: estimated (the spring cages' play over which the preload's sign is smoothed, about 0.06 deg; used only with a preload)}
  suspension_damping: {value: 5000.0, unit: N*m*s/rad, source: estimated (as the 30 m machine, link bushings, hoses; viscous part)}
  suspension_friction: {value: 800.0, unit: N*m, source: calibrated (on the 30 m machine, kept) (Coulomb friction of links, bushings, seals, MR off-state yield)}
  friction_velocity: {value: 0.005, unit: rad/s, source: estimated (smoothing of the friction's sign; about 0.3 deg/s)}
  damper_lever_arm: {value: 0.8, unit: m, source: estimated (as the 30 m machine, MR damper moment arm about P)}
  mr_time_constant: {value: 0.02, unit: s, source: estimated (MR fluid + coil current response)}
  # MR damper as a nonlinear device (docs/model.md, MR damper); the table rate c(I) at
  # mr_reference_velocity is kept exactly: F_y(I) + c0(I) v_ref = c(I) v_ref
  mr_model: {value: linear, unit: '-', source: estimated (linear | bingham | bouc_wen)}
  mr_reference_velocity: {value: 0.075, unit: m/s, source: measured (docs/field_figures.md, the table's rates are equivalent linear rates at 0.075 m/s)}
  mr_yield_fraction_0A: {value: 0.8, unit: '-', source: estimated (share of the 0 A table force at v_ref given as yield force)}
  mr_yield_fraction_2A: {value: 0.8, unit: '-', source: estimated (share at 2 A; linear in current between)}
  mr_smoothing_velocity: {value: 0.005, unit: m/s, source: estimated (Bingham tanh smoothing of the yield force's sign)}
  mr_preyield_displacement: {value: 0.001, unit: m, source: estimated (Bouc-Wen/Dahl pre-yield damper stroke, 1 mm)}
  # suspension friction: tanh Coulomb (suspension_friction, friction_velocity) or LuGre
  friction_model: {value: tanh, unit: '-', source: estimated (tanh | lugre)}
  friction_breakaway: {value: 800.0, unit: N*m, source: estimated (LuGre static/breakaway torque; sliding torque is suspension_friction)}
  stribeck_velocity: {value: 0.005, unit: rad/s, source: estimated (LuGre Stribeck velocity, about 0.3 deg/s)}
  bristle_stiffness: {value: 1.0e+6, unit: N*m/rad, source: estimated (LuGre presliding stiffness)}
  bristle_damping: {value: 0.0, unit: N*m*s/rad, source: estimated (LuGre bristle damping)}
  relaxation_rate_max: {value: 150.0, unit: 1/s, source: estimated (the Bouc-Wen and LuGre states relax no faster than this, 7 ms; keeps RK4 at 0.01 s stable, far above the 0.1-3 Hz content)}
  roll_stop_angle: {value: 0.0436332, unit: rad, source: measured (docs/field_figures.md +-2.5 deg with MR dampers; stock 3.0 deg = 0.0523599)}
  roll_stop_stiffness: {value: 5.0e+7, unit: N*m/rad, source: estimated (rubber stop, contact about 5-6 Hz)}
  roll_stop_damping: {value: 6.0e+5, unit: N*m*s/rad, source: estimated (about 0.2 of critical in contact)}
  # --- wings (hinged to the center section, raised by one cylinder each) ---
  hinge_lateral: {value: 1.6, unit: m, source: estimated (hinge y, center section half width)}
  hinge_below_pivot: {value: 0.35, unit: m, source: estimated (boom beam line below P)}
  wing_mass: {value: 420.0, unit: kg, source: estimated (30 m wing scaled by length)}
  wing_cg_from_hinge: {value: 6.1, unit: m, source: estimated (tapered truss)}
  wing_inertia: {value: 9400.0, unit: kg*m^2, source: estimated (about its own CG)}
  wing_length: {value: 16.4, unit: m, source: derived (tip at 18.0 m = half of 36 m)}
  cylinder_lever_arm: {value: 0.95, unit: m/rad, source: calibrated (on the 30 m machine, kept) (cylinder extension per wing angle)}
  cylinder_max_speed: {value: 0.09, unit: m/s, source: measured (docs/field_figures.md 90 mm/s at full valve)}
  cylinder_time_constant: {value: 0.08, unit: s, source: estimated (valve opening and oil compressibility)}
  cylinder_stroke: {value: 0.4, unit: m, source: estimated}
  cylinder_rest_extension: {value: 0.2, unit: m, source: estimated (wing level at this extension)}
  # wing flex: first vertical bending mode of each wing (docs/model.md, wing flex)
  wing_flex_enabled: {value: false, unit: '-', source: estimated (modal mass on a spring/damper normal to each wing)}
  wing_flex_frequency: {value: 2.0, unit: Hz, source: estimated (first vertical bending of a 12-15 m steel truss wing, 1-3 Hz; docs/model.md)}
  wing_flex_damping_ratio: {value: 0.03, unit: '-', source: estimated (welded/bolted steel truss, a few % of critical)}
  wing_flex_modal_mass: {value: 50.0, unit: kg, source: estimated (tip-normalised first-mode mass of a tapered truss, about 0.15 of the wing mass; docs/model.md)}
  wing_flex_point: {value: 13.4, unit: m, source: estimated (the modal mass at the wing tip, along the wing from the hinge)}
  # the cab's own roll on its mounts (docs/model.md, cab): the roof GPS reads chassis + cab roll
  cab_enabled: {value: false, unit: '-', source: estimated (GPS on the cab roof, docs/field_figures.md)}
  cab_roll_frequency: {value: 1.5, unit: Hz, source: estimated (suspended sprayer cab roll mode on its mounts, with gravity)}
  cab_damping_ratio: {value: 0.2, unit: '-', source: estimated (cab mount dampers)}
  cab_inertia_ratio: {value: 2.2, unit: '-', source: estimated ((J_m + m h_cg h_mount) / J_m; 1200 kg cab, CG 0.8 m above mounts 1.5 m above the roll axis, J_m 1200 kg*m^2 about the mounts)}
  cab_gravity_rate: {value: 7.8, unit: 1/s^2, source: estimated (m g h_cg / J_m, same cab)}
  # --- sensors ---
  sensor_names: {value: [L2, L1, R1, R2], unit: '-', source: measured (docs/field_figures.md naming)}
  sensor_positions: {value: [17.0, 8.5, -8.5, -17.0], unit: m, source: estimated (outer sensors near the wing tips)}
  target_height: {value: 1.0, unit: m, source: measured (docs/field_figures.md about 1 m)}
  ultrasonic_rate: {value: 20.0, unit: Hz, source: estimated (issue 3, about 20 Hz)}
  ultrasonic_latency: {value: 0.0, unit: s, source: estimated}
  ultrasonic_noise: {value: 0.005, unit: m, source: estimated}
  ultrasonic_min_range: {value: 0.25, unit: m, source: estimated}
  ultrasonic_max_range: {value: 2.5, unit: m, source: estimated}
  gps_rate: {value: 10.0, unit: Hz, source: measured (docs/field_figures.md 10 Hz)}
  gps_latency: {value: 0.1, unit: s, source: estimated (receiver + CAN delay)}
  gps_roll_noise: {value: 0.0003, unit: rad, source: estimated (dual-antenna roll, about 0.02 deg)}
  imu_enabled: {value: false, unit: '-', source: measured (the test machine had GPS only)}
  imu_rate: {value: 100.0, unit: Hz, source: measured (docs/field_figures.md recommended 100 Hz IMU)}
  imu_latency: {value: 0.01, unit: s, source: estimated}
  imu_roll_noise: {value: 0.0002, unit: rad, source: estimated}
  imu_rate_noise: {value: 0.001, unit: rad/s, source: estimated}
  pot_rate: {value: 100.0, unit: Hz, source: measured (docs/field_figures.md string pots 100 Hz)}
  pot_roll_noise: {value: 0.0001, unit: rad, source: estimated}
  pot_extension_noise: {value: 0.0002, unit: m, source: estimated}
  pot_rates_differenced: {value: false, unit: '-', source: estimated (the bus carries no rates; NaN)}
  # --- automatic boom height control (production, used by the terrain passes) ---
  height_control_deadband: {value: 0.25, unit: m, source: calibrated (terrain passes, docs/model.md: the per-wing loop of this model limit-cycles the boom roll mode on ISO class E at 0.1 m / 0.3 1/s; the widest band and slowest gain that keep the boom roll rate within 10 % of no height control)}
  height_control_gain: {value: 0.02, unit: 1/s, source: calibrated (see height_control_deadband; cylinder speed per metre of height error outside the band, valve limited)}
