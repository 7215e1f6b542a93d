# Tuned by `tune --suite full --samples 100 --seed 0 --opt-evals 20 --starts 2 --machine 30m_imu --cache /tmp/br_tune_imu/cache --out /tmp/br_tune_imu --write-preset config/controller_tuned_imu.yaml --no-progress`
# (model version 39d27adcae09a2f1, suite full, machine 30m_imu, seed 0). Regenerate with the same command; see docs/tuning.md.
# style skyhook, 23 kN*s/m, gate 0.67 deg/s.
# Tuning suite: StDev R2 0.971 x constant 0 A (family-weighted geometric mean of per-scenario ratios), chassis roll +0.11 % (limit 5 %).
/**/controller:
  ros__parameters:
    style: 'skyhook'              # trigger style (string)
    default_current: 0.0          # A per damper (5 kN*s/m) otherwise; also the fail-safe
    triggered_current: 0.467      # A per damper (23 kN*s/m) while the trigger fires
    hold_time: 0.5                # s, chassis trigger: time the triggered rate is held after the e
    ramp_time: 0.1                # s, chassis trigger: linear ramp from triggered to default rate 
    chassis_rate_deadband: 0.0    # rad/s (0.00 deg/s), chassis styles 2-6 fire only while |filtered chassis roll ra
    severity_gate: 0.01161        # rad/s (0.67 deg/s), chassis triggers enabled only while terrain severity exceeds
    stale_timeout: 0.3            # s, an input the active style needs with no valid sample for thi
    filter: 'ma5'                 # signal filter: 'ma5' (the study's 5-sample moving averages) 
    control_rate: 50.0            # Hz, control tick rate: one damper command per tick
    skyhook_mode: 'continuous'    # skyhook law: 'onoff' (triggered rate when the boom's motion 
    skyhook_gain: 60000.0         # N*s/m, continuous skyhook: equivalent sky damping rate
# Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll StDev change):
#   sine_1.0deg_2s                   74.5 mm (1.21x of 61.6 mm), chassis +1.1 %
#   sine_1.0deg_4s                  181.0 mm (0.85x of 212.8 mm), chassis +0.5 %
#   sine_2.0deg_2s                   87.1 mm (1.11x of 78.6 mm), chassis +0.2 %
#   sine_2.0deg_4s                  297.8 mm (1.09x of 273.5 mm), chassis +2.8 %
#   sine_3.5deg_2s                  616.3 mm (0.95x of 651.8 mm), chassis -1.4 %
#   sine_3.5deg_4s                  634.7 mm (0.92x of 690.2 mm), chassis -1.7 %
#   ramp                           2.263 deg (1.02x of 2.218 deg), chassis -0.2 %
#   terrain_mild                     63.5 mm (0.96x of 66.0 mm), chassis +0.1 %
#   terrain_mild (seed 1)            52.9 mm (0.99x of 53.6 mm), chassis +0.3 %
#   terrain_mild (seed 2)            64.8 mm (0.95x of 68.5 mm), chassis +0.3 %
#   terrain_medium                  183.5 mm (0.97x of 190.2 mm), chassis +0.3 %
#   terrain_medium (seed 1)         160.6 mm (0.84x of 191.8 mm), chassis +0.3 %
#   terrain_medium (seed 2)         261.2 mm (0.95x of 274.4 mm), chassis +0.2 %
#   terrain_medium (seed 3)         169.4 mm (0.91x of 185.6 mm), chassis +0.1 %
#   terrain_aggressive              210.8 mm (0.88x of 239.6 mm), chassis +0.1 %
#   terrain_aggressive (seed 1)     170.9 mm (1.01x of 169.8 mm), chassis +0.0 %
#   terrain_aggressive (seed 2)     194.6 mm (0.83x of 235.6 mm), chassis +0.1 %
#   terrain_aggressive (seed 3)     169.9 mm (0.96x of 176.7 mm), chassis +0.2 %
#   wing_raise                      111.0 mm (1.00x of 111.0 mm), chassis +0.0 %
# Held-out check (height ratio / chassis roll change): tuned 0.954 / +0.35 %; study style 5 field 0.992 / +1.03 %; study style 5 0.939 / +0.97 %; constant 2.0 A 0.924 / +1.00 %.
