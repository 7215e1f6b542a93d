# Tuned by `tune --suite full --samples 200 --seed 0 --opt-evals 20 --starts 3 --max-chassis-increase 5 --machine 30m --cache /tmp/tune_gps/cache --out /tmp/tune_gps --write-preset config/controller_tuned.yaml --no-progress`
# (model version fae4939e44e3247d, suite full, machine 30m, seed 0). Regenerate with the same command; see docs/tuning.md.
# style 5, 123 kN*s/m, hold 0.50 s, ramp 0.50 s, dead band 0.00 deg/s, gate 0.00 deg/s.
# Tuning suite: StDev R2 0.751 x constant 0 A (family-weighted geometric mean of per-scenario ratios), chassis roll +0.07 % (limit 5 %).
/**/controller:
  ros__parameters:
    style: '5'                    # trigger style (string)
    default_current: 0.0          # A per damper (5 kN*s/m) otherwise; also the fail-safe
    triggered_current: 2.0        # A per damper (123 kN*s/m) while the trigger fires
    hold_time: 0.5                # s, chassis trigger: time the triggered rate is held after the e
    ramp_time: 0.5                # s, chassis trigger: linear ramp from triggered to default rate 
    chassis_rate_deadband: 0.0    # rad/s (0.00 deg/s), chassis styles 2-6 fire only while |filtered chassis roll ra
    severity_gate: 0.0            # rad/s (0.00 deg/s), chassis triggers enabled only while terrain severity exceeds
    stale_timeout: 0.3            # s, an input the active style needs with no valid sample for thi
    filter: 'ma5'                 # signal filter: 'ma5' (the study's 5-sample moving averages) 
    control_rate: 50.0            # Hz, control tick rate: one damper command per tick
# Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll StDev change):
#   sine_1.0deg_2s                  108.6 mm (3.05x of 35.6 mm), chassis +7.4 %
#   sine_1.0deg_4s                  155.5 mm (1.31x of 118.9 mm), chassis +2.9 %
#   sine_2.0deg_2s                  201.5 mm (3.90x of 51.7 mm), chassis +6.4 %
#   sine_2.0deg_4s                  300.4 mm (0.63x of 479.2 mm), chassis -1.6 %
#   sine_3.5deg_2s                  691.5 mm (1.00x of 690.4 mm), chassis -8.4 %
#   sine_3.5deg_4s                  513.9 mm (0.77x of 665.7 mm), chassis -3.3 %
#   ramp                           2.466 deg (1.04x of 2.374 deg), chassis -1.1 %
#   terrain_mild                     33.8 mm (0.76x of 44.3 mm), chassis -0.1 %
#   terrain_mild (seed 1)            33.7 mm (0.71x of 47.7 mm), chassis +0.6 %
#   terrain_mild (seed 2)            36.3 mm (0.75x of 48.6 mm), chassis +0.3 %
#   terrain_medium                   93.9 mm (0.68x of 139.1 mm), chassis +0.8 %
#   terrain_medium (seed 1)         100.2 mm (0.70x of 143.6 mm), chassis +1.6 %
#   terrain_medium (seed 2)          92.9 mm (0.42x of 219.5 mm), chassis +1.0 %
#   terrain_medium (seed 3)          90.2 mm (0.43x of 210.8 mm), chassis -0.8 %
#   terrain_aggressive              105.3 mm (0.47x of 223.8 mm), chassis +0.6 %
#   terrain_aggressive (seed 1)      98.5 mm (0.52x of 189.0 mm), chassis -0.7 %
#   terrain_aggressive (seed 2)     104.6 mm (0.70x of 150.1 mm), chassis -0.1 %
#   terrain_aggressive (seed 3)     108.1 mm (0.76x of 141.4 mm), chassis +0.7 %
#   wing_raise                       59.7 mm (0.52x of 115.8 mm), chassis +45.6 %
# Held-out check (height ratio / chassis roll change): tuned 0.670 / +0.18 %; study style 5 field 0.834 / +0.27 %; study style 5 0.670 / +0.18 %; constant 2.0 A 0.664 / +0.16 %.
