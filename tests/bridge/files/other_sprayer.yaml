# Another sprayer: 11-bit IDs, an IMU, boom and heights in one frame. Configuration only.
dbc: other_sprayer.dbc
match_j1939_by_pgn: false
bus: {interface: virtual, channel: other}
chassis:
  publish_on: ImuAttitude
  source: IMU
  fields:
    roll: {message: ImuAttitude, signal: Roll, unit: rad}
    roll_rate: {message: ImuAttitude, signal: RollRate, unit: rad/s, sign: -1}
    speed: {message: ImuAttitude, signal: Speed, unit: m/s}
  valid: {valid: [roll]}
boom:
  publish_on: BoomSensors
  fields:
    roll: {message: BoomSensors, signal: BoomAngle, unit: deg}
    left_cylinder_extension: {message: BoomSensors, signal: CylL, unit: mm}
    right_cylinder_extension: {message: BoomSensors, signal: CylR, unit: mm}
  valid: {roll_valid: [roll], cylinders_valid: [left_cylinder_extension, right_cylinder_extension]}
heights:
  publish_on: BoomSensors
  target_height_m: 0.5
  sensors:
    - {name: L, position_m: 10.0, message: BoomSensors, signal: HeightLeft, unit: cm}
    - {name: R, position_m: -10.0, message: BoomSensors, signal: HeightRight, unit: cm}
command:
  message: Damp
  currents: [{signal: I1}, {signal: I2}, {signal: I3}, {signal: I4}]
  mode: M
  counter: Cnt
  checksum: {signal: Sum, algorithm: sum8}
