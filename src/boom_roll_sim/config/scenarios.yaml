# Named simulator scenarios (boom_roll_sim.scenarios). Every event starts at t = 0 s.
# kind: wing_raise | sine | step | release | ramp | terrain (drive_file:<path> is built-in;
# drive_file:<drive.csv>,ground_file:<ground.csv> adds the ground under the sensors).
# duration (s): default run length; metric_window [t0, t1] (s).
# height_control: the production automatic boom height control runs (wings follow the ground).
# boom_ground: level (0), mean (mean of the wheel tracks), plane (through the wheel tracks) or
# surface (terrain only, the default there: the 2D ground under each sensor; docs/terrain.md).
wing_raise:
  kind: wing_raise
  duration: 6.0
  metric_window: [0.0, 6.0]
  side: left               # cylinder raised
  raise_time: 1.0          # s at full valve command (cylinder_max_speed)
sine:                      # template for sine_<A>deg_<P>s; A and P come from the name
  kind: sine
  duration: 30.0
  metric_window: [0.0, 30.0]
step_5deg:
  kind: step
  duration: 15.0
  metric_window: [0.0, 15.0]
  amplitude_deg: 5.0
  rise_time: 0.2           # s, raised-cosine edge of the differential wheel step
release_5deg:
  kind: release
  duration: 15.0
  metric_window: [0.0, 15.0]
  amplitude_deg: 5.0       # boom released from 5 deg relative to the chassis
  roll_stops: false        # 5 deg is beyond the +-2.5 deg stops: the classic pendulum check
ramp:
  kind: ramp
  duration: 12.0
  metric_window: [0.0, 12.0]
  speed_kmh: 16.0
  height: 0.45
  slope_deg: 10.0
  flat: 3.0
  side: left
  boom_ground: level
  lead_in: 0.0             # m before the ramp's foot at t = 0
# Terrain passes at 19.3 km/h, calibrated to the study's field severity figures (docs/field_figures.md;
# docs/model.md, terrain severity): filtered chassis roll rate StDev medium 0.94, aggressive
# 1.04 deg/s; boom roll rate mild/medium 0.15/0.42. Ground (docs/terrain.md):
#   boom_ground surface (default): one 2D isotropic ISO 8608 surface (terrain.surface_lines),
#     sampled under both wheel tracks and under every ultrasonic sensor, boom_behind_axle m
#     behind the rear axle; track and sensor profiles are correlated at long wavelengths only
#     (isotropic coherence, Dodds & Robson 1973); coherence_n is not used.
#   boom_ground plane / mean: the previous model, two tracks with coherence
#     1/(1+(n/coherence_n)^2) (terrain.iso8608_tracks) and the ground under the boom the plane
#     through them (or their mean). The *_plane scenarios select it with the same track
#     realisations as before (realisation_of: the name that seeds the terrain).
terrain_mild: &terrain_mild
  kind: terrain
  duration: 60.0
  metric_window: [0.0, 60.0]
  speed_kmh: 19.3
  gd0: 512.0e-6            # m^3, Gd(0.1 /m) at the ISO 8608 C/D class boundary (calibrated: mild/medium boom roll rate 0.15/0.42 of the field)
  coherence_n: 0.08        # cycles/m, plane/mean only: track coherence 0.5 at 12.5 m wavelength (estimated)
  height_control: true     # the production machine runs it in the field
  boom_ground: surface
  boom_behind_axle: 2.0    # m, sensor line behind the rear axle (estimated; self-propelled rear-mounted boom)
terrain_medium: &terrain_medium
  kind: terrain
  duration: 60.0
  metric_window: [0.0, 60.0]
  speed_kmh: 19.3
  gd0: 4096.0e-6           # m^3, ISO 8608 class E geometric mean (calibrated: 0.94 deg/s field chassis roll rate StDev)
  coherence_n: 0.08
  height_control: true
  boom_ground: surface
  boom_behind_axle: 2.0
terrain_aggressive: &terrain_aggressive
  kind: terrain
  duration: 60.0
  metric_window: [0.0, 60.0]
  speed_kmh: 19.3
  gd0: 4096.0e-6           # m^3, as medium (the field: aggressive ~ medium, 1.04 vs 0.94 deg/s) ...
  coherence_n: 0.08
  height_control: true
  boom_ground: surface
  boom_behind_axle: 2.0
  # ... plus the diagonal waterway (docs/field_figures.md, 45 deg) across the whole width; depth calibrated to
  # the +10 % of the field (with the plane ground)
  waterway: {distance: 150.0, width: 3.0, depth: 0.15, angle_deg: 45.0}
# The previous ground model (two tracks, the plane through them under the boom), same tracks
# per seed as terrain_* had before the 2D surface.
terrain_mild_plane:
  <<: *terrain_mild
  boom_ground: plane
  realisation_of: terrain_mild
terrain_medium_plane:
  <<: *terrain_medium
  boom_ground: plane
  realisation_of: terrain_medium
terrain_aggressive_plane:
  <<: *terrain_aggressive
  boom_ground: plane
  realisation_of: terrain_aggressive
