# boom_roll CAN bridge mapping: which DBC message and signal feeds which field of the sample
# types (boom_roll_controller/samples.py, field for field the boom_roll_msgs messages).
# Another sprayer's DBC: point `dbc` at it and edit the message/signal names and units here.
# `unit` is the unit the DBC scales the signal to (it must match the DBC's unit when the DBC
# gives one); the bridge converts to SI. `sign: -1` flips a sensor mounted the other way.
# Raw values in a signal's VAL_ table or outside its DBC [min|max] (J1939 error 0xFE..,
# not available 0xFF.., out of range) become NaN with the flag below false.
dbc: boom_roll.dbc                # relative to this file
match_j1939_by_pgn: true          # 29-bit IDs match on the PGN, any priority and source address

bus:
  interface: socketcan            # python-can interface: socketcan, virtual, pcan, kvaser, ...
  channel: can0
  bitrate: 250000                 # used by interfaces that set it (not socketcan: ip link does)
  receive_filters: auto           # auto: kernel filters for the mapped messages; none: all frames
  receive_queue_size: 4096        # frames buffered between the receive thread and the node
  reconnect_initial_s: 0.1        # back-off after a bus fault, doubling up to reconnect_max_s
  reconnect_max_s: 5.0
  send_failures_before_reconnect: 25
  idle_warn_s: 1.0                # no frame for this long: warn once (diagnostics), no log flood
  options: {}                     # extra python-can Bus(...) arguments

chassis:                          # -> /chassis/state
  publish_on: SSI                 # a slope frame publishes, with the latest rate and speed
  source: GPS
  max_age_s: 0.35                 # rate/speed older than this (3.5 GPS periods) -> NaN
  fields:
    roll: {message: SSI, signal: RollAngle, unit: deg}
    pitch: {message: SSI, signal: PitchAngle, unit: deg}
    roll_rate: {message: ARI, signal: RollRate, unit: deg/s}
    yaw_rate: {message: ARI, signal: YawRate, unit: deg/s}
    speed: {message: CCVS1, signal: WheelBasedVehicleSpeed, unit: km/h}
  valid:
    valid: [roll, pitch]

boom:                             # -> /boom/state
  publish_on: BRP                 # the 100 Hz potentiometer frame publishes
  max_age_s: 0.05
  fields:
    roll: {message: BRP, signal: BoomRollAngle, unit: deg}
    left_cylinder_extension: {message: WCY, signal: LeftCylinderExtension, unit: mm}
    right_cylinder_extension: {message: WCY, signal: RightCylinderExtension, unit: mm}
  valid:
    roll_valid: [roll]
    cylinders_valid: [left_cylinder_extension, right_cylinder_extension]

heights:                          # -> /boom/heights, sensors left to right
  publish_on: USH
  max_age_s: 0.5
  target_height_m: 1.0
  sensor_range_m: [0.25, 2.5]     # the ultrasonic sensors' measuring range: Range.min/max_range
                                  # (estimated, as the sim's machine files; set from the datasheet;
                                  # per sensor: range_m: [min, max]); absent: the DBC signal's scale
  sensors:
    - {name: L2, position_m: 14.0, message: USH, signal: HeightL2, unit: mm}
    - {name: L1, position_m: 7.0, message: USH, signal: HeightL1, unit: mm}
    - {name: R1, position_m: -7.0, message: USH, signal: HeightR1, unit: mm}
    - {name: R2, position_m: -14.0, message: USH, signal: HeightR2, unit: mm}

command:                          # /damper/command -> the only application frame the bridge transmits
  message: DCMD
  currents:                       # DamperCommand.currents order
    - {signal: CurrentLeftOuter, unit: mA}
    - {signal: CurrentLeftInner, unit: mA}
    - {signal: CurrentRightInner, unit: mA}
    - {signal: CurrentRightOuter, unit: mA}
  max_current_a: 2.0              # currents are clamped to [0, max_current_a]
  mode: Mode
  counter: RollingCounter
  checksum: {signal: Checksum, algorithm: crc8_sae_j1850}
  rate_hz: 50.0                   # the damper ECU expects a frame every 20 ms
  timeout_s: 0.2                  # no /damper/command for this long -> 0 A (passive MR fail-safe)

j1939:                            # J1939-81 address claim before the command frame goes out
                                  # (bridge parameters j1939.* override; j1939.address_claim:=false: off)
  preferred_address: 0x27         # 0-253; the DBC's command ID carries 0x27, replaced by the claimed one
  arbitrary_address_capable: true # lost contention -> next free of 128-247 (false: Cannot Claim, silent)
  industry_group: 2               # 0-7; 2 agricultural and forestry equipment
  vehicle_system_instance: 0      # 0-15
  vehicle_system: 0               # 0-127
  function: 255                   # 0-255; 255 not specified
  function_instance: 0            # 0-31
  ecu_instance: 0                 # 0-7
  manufacturer_code: 0            # 0-2047; SET PER UNIT (with identity_number): 0 and 0 are a placeholder
  identity_number: 0              # 0-2097151; unique per unit (a serial number); the bridge refuses to
                                  # claim with the placeholder on a real bus: -p j1939.identity_number:=N
