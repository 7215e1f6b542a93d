# Beyond the study: continuous clipped semi-active skyhook on boom rate to ground, between the
# default (5 kN*s/m) and triggered (123 kN*s/m) rates.
/**/controller:
  ros__parameters:
    style: 'skyhook'              # trigger style (string): skyhook law
    skyhook_mode: 'continuous'    # law (string): continuous clipped (or onoff)
    skyhook_gain: 60000.0         # N*s/m, equivalent sky damping rate
    default_current: 0.0          # A per damper, the minimum rate (5 kN*s/m)
    triggered_current: 2.0        # A per damper, the maximum rate (123 kN*s/m)
    stale_timeout: 0.3            # s, inputs silent this long -> fail-safe (0 A)
    filter: 'ma5'                 # filter (string): 5-sample moving averages
    control_rate: 50.0            # Hz, damper command rate
