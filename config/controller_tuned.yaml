# Tuned by `tune --suite full --samples 200 --seed 0 --opt-evals 20 --starts 3 --max-chassis-increase 5 --cache /tmp/tune_full/cache --out /tmp/tune_full --write-preset config/controller_tuned.yaml`
# (model version c479fc035f2969af, suite full, machine 30m, seed 0). Regenerate with the same command; see docs/tuning.md.
# style 5, 9 kN*s/m, hold 1.94 s, ramp 1.07 s, dead band 0.32 deg/s, gate 1.15 deg/s.
# Tuning suite: StDev R2 0.955 x constant 0 A (mean of per-scenario ratios), chassis roll -0.52 % (limit 5 %).
controller:
  ros__parameters:
    style: '5'                    # trigger style (string)
    default_current: 0.0          # A per damper (5 kN*s/m) otherwise; also the fail-safe
    triggered_current: 0.118      # A per damper (9 kN*s/m) while the trigger fires
    hold_time: 1.944              # s, chassis trigger: time the triggered rate is held after the e
    ramp_time: 1.075              # s, chassis trigger: linear ramp from triggered to default rate 
    chassis_rate_deadband: 0.00565 # rad/s (0.32 deg/s), chassis styles 2-6 fire only while |filtered chassis roll ra
    severity_gate: 0.02005        # rad/s (1.15 deg/s), chassis triggers enabled only while terrain severity exceeds
    stale_timeout: 0.3            # s, an input the active style needs with no valid sample for thi
    filter: 'ma5'                 # signal filter: 'ma5' (the study's 5-sample moving averages) 
    control_rate: 50.0            # Hz, control tick rate: one damper command per tick
# Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll StDev change):
#   sine_1.0deg_2s                   42.4 mm (1.06x of 39.8 mm), chassis +0.1 %
#   sine_1.0deg_4s                  133.2 mm (1.00x of 133.2 mm), chassis +0.0 %
#   sine_2.0deg_2s                   61.8 mm (1.07x of 57.9 mm), chassis +0.1 %
#   sine_2.0deg_4s                  206.0 mm (0.37x of 556.0 mm), chassis -5.5 %
#   sine_3.5deg_2s                  618.2 mm (0.98x of 628.4 mm), chassis -0.2 %
#   sine_3.5deg_4s                  630.6 mm (1.01x of 625.6 mm), chassis -0.0 %
#   ramp                           2.380 deg (1.00x of 2.374 deg), chassis -0.1 %
#   terrain_mild                     32.4 mm (1.00x of 32.4 mm), chassis +0.0 %
#   terrain_medium                   33.8 mm (1.00x of 33.8 mm), chassis +0.0 %
#   terrain_aggressive               74.2 mm (1.01x of 73.5 mm), chassis -0.0 %
#   wing_raise                      129.8 mm (1.00x of 129.8 mm), chassis +0.0 %
# Held-out check (height ratio / chassis roll change): tuned 0.979 / +0.08 %; study style 5 field 1.062 / -3.26 %; study style 5 1.027 / +1.24 %.
