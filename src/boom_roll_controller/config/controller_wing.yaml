# Wing trigger alone, as in the study: 64 kN*s/m (1.0 A) while a wing cylinder moves,
# hold 0.5 s, ramp 0.5 s back to the default.
/**/controller:
  ros__parameters:
    style: 'wing'                 # trigger style (string): wing trigger alone
    default_current: 0.0          # A per damper (5 kN*s/m)
    wing_triggered_current: 1.0   # A per damper (64 kN*s/m) while a wing moves
    wing_hold_time: 0.5           # s, hold after the cylinders stop
    wing_ramp_time: 0.5           # s, linear ramp down after the hold
    wing_rate_threshold: 0.02     # m/s, |cylinder extension rate| above which a wing is moving
    stale_timeout: 0.3            # s, cylinders silent this long -> fail-safe (0 A)
    control_rate: 50.0            # Hz, damper command rate
