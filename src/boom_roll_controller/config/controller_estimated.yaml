# Issue 15 (docs/controller2.md): skyhook force law (yield-dominated MR force) on the lag-compensating estimator
# (Kalman filter of the boom's angle to ground from the late 10 Hz GPS and the 100 Hz pot),
# acting only while the relative roll heads for the +-2.5 deg stops (end-stop gate).
/**/controller:
  ros__parameters:
    style: 'estimated'            # trigger style (string): law on the estimator's outputs
    skyhook_mode: 'continuous'    # law (string): unused with estimated_force_law true
    estimated_force_law: true     # rate = gain * |w_des| / reference rate, clipped, while w_des and w_b agree
    estimated_reference_rate: 0.05  # rad/s, 0.075 m/s over the 1.49 m damper lever arm
    skyhook_gain: 60000.0         # N*s/m, equivalent sky damping rate
    estimated_gate_angle: 0.02618 # rad (1.5 deg): act only while |phi_b + w_b T| exceeds this
    estimated_gate_lookahead: 0.1 # s, look-ahead T of the gate
    estimated_angle_gain: 0.0     # 1/s, angle-to-ground term of the desired force (0 = pure skyhook)
    estimator_track: 'boom'       # tracked angle (string): the boom's angle to ground
    estimator_latency: 0.1        # s, the machine's gps_latency (IMU machine: 0.01)
    estimator_process_noise: 2.0  # rad^2/s^5, white jerk of the tracked angle
    estimator_meas_noise: 0.0005  # rad, GPS roll + pot noise
    estimator_pot_bandwidth: 60.0 # rad/s, pot alpha-beta tracker
    default_current: 0.0          # A per damper, the minimum rate (5 kN*s/m) and fail-safe
    triggered_current: 2.0        # A per damper, the maximum rate (123 kN*s/m)
    stale_timeout: 0.3            # s, inputs silent this long -> fail-safe (0 A)
    filter: 'ma5'                 # filter (string): the core's filters (severity, status)
    control_rate: 50.0            # Hz, damper command rate
