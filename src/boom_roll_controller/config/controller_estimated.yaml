# Style estimated (docs/controller2.md): pendulum-mode skyhook on the lag-compensating estimator
# (Kalman filter of the boom's angle to ground from the late 10 Hz GPS and the 100 Hz pot).
# The boom's absolute rate, low-passed at 0.6 Hz (where the GPS estimate is good), is damped
# against the sky by the force law whenever the relative motion lets the damper push that
# way; the 0.14 Hz boom mode, which amplifies the chassis roll on natural terrain (|theta/phi|
# 1.3-1.4 at 0.05-0.2 Hz at 0 A), is what it damps (a band-pass at the mode instead lost on
# mild terrain, where friction holds the boom and the useful band is wider). A gate keeps it
# passive under a steady forced roll above the mode (a scripted sine: there the passive boom
# is isolated): it acts where the chassis has its own 1.7 Hz roll (natural ground) or where
# the boom swings more than the chassis rolls (its own mode, a swing after a bump). The earlier end-stop term (skyhook_gain
# on the unfiltered estimate, gated near the stops) is off: skyhook_gain 0. The rates come from the
# model-based estimator (estimator_model pendulum): the suspension torque the 100 Hz pot gives
# drives a model of the boom and its wing flex between the late GPS samples. The mode term's
# corner and gain follow the estimator model's pendulum (its frequency from the centring spring,
# gravity and the boom's inertia, generated from the machine file: controller_estimated_<machine>.yaml):
# a stiff suspension whose boom follows the chassis has its mode near 1 Hz, and the term moves
# with it (docs/controller3.md). The study's wing trigger (1 A while a wing cylinder moves, on
# the 30 m machine; each machine's current and hold generated from its boom inertia and damper
# lever arm) runs beside it: the law itself does not see a wing raise. The lock term (the boom
# held to a still chassis) is off: over the bracket it costs the 30 m sines (docs/controller3.md).
/**/controller:
  ros__parameters:
    style: 'estimated'            # trigger style (string): law on the estimator's outputs
    estimated_mode_damping_ratio: 4.2  # mode term's gain as a damping ratio of the model's pendulum (30 m: 90 kN*s/m)
    estimated_mode_cutoff_ratio: 3.0   # mode term's low-pass corner / the model's pendulum frequency (30 m: 0.6 Hz)
    estimated_mode_gain: 90000.0  # N*s/m, force-law gain (unused with estimated_mode_damping_ratio > 0)
    estimated_mode_filter: 'lowpass'  # mode term's filter (string): two poles at the cutoff
    estimated_mode_cutoff: 0.6    # Hz, two-pole low-pass (unused with estimated_mode_cutoff_ratio > 0)
    estimated_mode_frequency: 0.14  # Hz, 'bandpass' resonator's centre (unused with 'lowpass')
    estimated_mode_q: 1.0         # 'bandpass' resonator's quality factor (unused)
    estimated_terrain_ratio: 0.3  # mode term only while chassis roll RMS 1-3 Hz > 0.3 x 0.1-0.7 Hz
    estimated_free_ratio: 1.0     # ... or the boom's angle to ground 0.1-0.7 Hz > 1.0 x chassis roll
    estimated_terrain_window: 5.0 # s, the gate's power estimates
    estimated_mode_max_current: 2.0  # A per damper, the mode term's largest current
    estimated_lock_rate: 0.0      # rad/s, lock term off; tried: 0.05 (lock while the chassis roll rate RMS is below this)
    estimated_lock_ratio: 1.0     # ... and the boom rate to ground's RMS above 1.0 x the chassis'
    estimated_lock_window: 0.3    # s, the lock term's power estimates
    estimated_lock_current: 2.0   # A per damper, the lock (the boom held to a still chassis)
    wing_trigger: true            # the study's wing trigger beside the law
    wing_triggered_current: 1.0   # A per damper while a wing cylinder moves (64 kN*s/m; generated per machine)
    wing_hold_time: 0.5           # s, hold after the cylinders stop (generated per machine)
    wing_ramp_time: 0.5           # s, linear ramp down after the hold
    estimated_reference_rate: 0.05  # rad/s, 0.075 m/s over the 1.49 m damper lever arm
    skyhook_gain: 0.0             # N*s/m, end-stop term off (docs/controller2.md's end-stop-only variant: 60000)
    skyhook_mode: 'continuous'    # law (string): unused with estimated_force_law true
    estimated_force_law: true     # end-stop term's law (unused with skyhook_gain 0)
    estimated_gate_angle: 0.02618 # rad (1.5 deg): end-stop term's gate (unused with skyhook_gain 0)
    estimated_gate_lookahead: 0.1 # s, look-ahead T of the gate
    estimated_angle_gain: 0.0     # 1/s, angle-to-ground term of the end-stop term
    estimator_model: 'pendulum'   # estimator (string): Kalman filter of the boom's roll-plane model
                                  # (docs/estimator_model.md); 'kinematic': the constant-acceleration filter
    estimator_track: 'boom'       # tracked angle (string): the boom's angle to ground
    estimator_latency: 0.1        # s, the machine's gps_latency (IMU machine: 0.01)
    estimator_process_noise: 2.0  # rad^2/s^5, white jerk of the tracked angle
    estimator_meas_noise: 0.0005  # rad, GPS roll + pot noise
    estimator_pot_bandwidth: 60.0 # rad/s, pot alpha-beta tracker
    default_current: 0.0          # A per damper, the minimum rate (5 kN*s/m) and fail-safe
    triggered_current: 2.0        # A per damper, the end-stop term's maximum (123 kN*s/m)
    stale_timeout: 0.3            # s, inputs silent this long -> fail-safe (0 A)
    filter: 'ma5'                 # filter (string): the core's filters (severity, status)
    control_rate: 50.0            # Hz, damper command rate
