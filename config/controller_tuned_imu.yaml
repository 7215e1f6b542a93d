# Tuned by `tune --suite full --samples 200 --seed 0 --opt-evals 20 --starts 3 --max-chassis-increase 5 --machine 30m_imu --cache /tmp/tune_imu/cache --out /tmp/tune_imu --write-preset config/controller_tuned_imu.yaml --no-progress`
# (model version fae4939e44e3247d, suite full, machine 30m_imu, seed 0). Regenerate with the same command; see docs/tuning.md.
# style 5, 122 kN*s/m, hold 0.87 s, ramp 0.68 s, dead band 0.00 deg/s, gate 0.00 deg/s.
# Tuning suite: StDev R2 0.751 x constant 0 A (family-weighted geometric mean of per-scenario ratios), chassis roll +0.06 % (limit 5 %).
/**/controller:
  ros__parameters:
    style: '5'                    # trigger style (string)
    default_current: 0.0          # A per damper (5 kN*s/m) otherwise; also the fail-safe
    triggered_current: 1.989      # A per damper (122 kN*s/m) while the trigger fires
    hold_time: 0.873              # s, chassis trigger: time the triggered rate is held after the e
    ramp_time: 0.681              # s, chassis trigger: linear ramp from triggered to default rate 
    chassis_rate_deadband: 0.0    # rad/s (0.00 deg/s), chassis styles 2-6 fire only while |filtered chassis roll ra
    severity_gate: 0.0            # rad/s (0.00 deg/s), chassis triggers enabled only while terrain severity exceeds
    stale_timeout: 0.3            # s, an input the active style needs with no valid sample for thi
    filter: 'ma5'                 # signal filter: 'ma5' (the study's 5-sample moving averages) 
    control_rate: 50.0            # Hz, control tick rate: one damper command per tick
# Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll StDev change):
#   sine_1.0deg_2s                  110.9 mm (3.11x of 35.6 mm), chassis +7.4 %
#   sine_1.0deg_4s                  155.8 mm (1.31x of 118.9 mm), chassis +2.9 %
#   sine_2.0deg_2s                  206.2 mm (3.99x of 51.7 mm), chassis +6.5 %
#   sine_2.0deg_4s                  300.8 mm (0.63x of 479.2 mm), chassis -1.6 %
#   sine_3.5deg_2s                  693.1 mm (1.00x of 690.4 mm), chassis -8.2 %
#   sine_3.5deg_4s                  516.4 mm (0.78x of 665.7 mm), chassis -3.4 %
#   ramp                           2.439 deg (1.05x of 2.316 deg), chassis -1.1 %
#   terrain_mild                     33.9 mm (0.77x of 44.3 mm), chassis -0.2 %
#   terrain_mild (seed 1)            34.0 mm (0.71x of 47.7 mm), chassis +0.6 %
#   terrain_mild (seed 2)            36.3 mm (0.75x of 48.6 mm), chassis +0.1 %
#   terrain_medium                   94.0 mm (0.68x of 139.1 mm), chassis +0.8 %
#   terrain_medium (seed 1)         100.4 mm (0.70x of 143.6 mm), chassis +1.6 %
#   terrain_medium (seed 2)          92.9 mm (0.42x of 219.5 mm), chassis +1.2 %
#   terrain_medium (seed 3)          90.6 mm (0.43x of 210.8 mm), chassis -0.8 %
#   terrain_aggressive              105.4 mm (0.47x of 223.8 mm), chassis +0.6 %
#   terrain_aggressive (seed 1)      98.6 mm (0.52x of 189.0 mm), chassis -0.8 %
#   terrain_aggressive (seed 2)     105.1 mm (0.70x of 150.1 mm), chassis -0.1 %
#   terrain_aggressive (seed 3)     108.1 mm (0.76x of 141.4 mm), chassis +0.7 %
#   wing_raise                       57.6 mm (0.50x of 115.8 mm), chassis +57.9 %
# Held-out check (height ratio / chassis roll change): tuned 0.666 / +0.17 %; study style 5 field 0.950 / +0.10 %; study style 5 0.692 / +0.18 %; constant 2.0 A 0.664 / +0.15 %.
