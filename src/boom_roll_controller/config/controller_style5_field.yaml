# Chassis trigger style 5, field version: 123 kN*s/m (2.0 A) while the boom rolls faster to
# ground than the chassis, with the 0.5 deg/s dead band on the chassis roll rate.
/**/controller:
  ros__parameters:
    style: '5'                    # trigger style (string): study style 5
    default_current: 0.0          # A per damper (5 kN*s/m)
    triggered_current: 2.0        # A per damper (123 kN*s/m) while the event lasts
    hold_time: 0.5                # s, hold after the event ends
    ramp_time: 0.1                # s, linear ramp down after the hold
    chassis_rate_deadband: 0.008727  # rad/s (0.5 deg/s), no trigger below this chassis roll rate
    stale_timeout: 0.3            # s, 3 GPS periods without a valid sample -> fail-safe (0 A)
    filter: 'ma5'                 # filter (string): the study's 5-sample moving averages (10 Hz GPS)
    control_rate: 50.0            # Hz, damper command rate
