# Tuned by `tune --suite full --samples 100 --seed 0 --opt-evals 20 --starts 2 --machine 30m --cache /tmp/br_tune_gps/cache --out /tmp/br_tune_gps --write-preset config/controller_tuned.yaml --no-progress`
# (model version 39d27adcae09a2f1, suite full, machine 30m, seed 0). Regenerate with the same command; see docs/tuning.md.
# style skyhook, 102 kN*s/m, gate 0.68 deg/s.
# Tuning suite: StDev R2 0.933 x constant 0 A (family-weighted geometric mean of per-scenario ratios), chassis roll +0.98 % (limit 5 %).
/**/controller:
  ros__parameters:
    style: 'skyhook'              # trigger style (string)
    default_current: 0.0          # A per damper (5 kN*s/m) otherwise; also the fail-safe
    triggered_current: 1.657      # A per damper (102 kN*s/m) while the trigger fires
    hold_time: 0.5                # s, chassis trigger: time the triggered rate is held after the e
    ramp_time: 0.1                # s, chassis trigger: linear ramp from triggered to default rate 
    chassis_rate_deadband: 0.0    # rad/s (0.00 deg/s), chassis styles 2-6 fire only while |filtered chassis roll ra
    severity_gate: 0.0119         # rad/s (0.68 deg/s), chassis triggers enabled only while terrain severity exceeds
    stale_timeout: 0.3            # s, an input the active style needs with no valid sample for thi
    filter: 'ma5'                 # signal filter: 'ma5' (the study's 5-sample moving averages) 
    control_rate: 50.0            # Hz, control tick rate: one damper command per tick
    skyhook_mode: 'continuous'    # skyhook law: 'onoff' (triggered rate when the boom's motion 
    skyhook_gain: 60000.0         # N*s/m, continuous skyhook: equivalent sky damping rate
# Scores on the tuning suite (height metric, ratio to constant 0 A; chassis roll StDev change):
#   sine_1.0deg_2s                  278.6 mm (4.52x of 61.6 mm), chassis +34.1 %
#   sine_1.0deg_4s                  171.3 mm (0.81x of 212.8 mm), chassis +0.3 %
#   sine_2.0deg_2s                  380.3 mm (4.84x of 78.6 mm), chassis +15.5 %
#   sine_2.0deg_4s                  349.0 mm (1.28x of 273.5 mm), chassis +4.6 %
#   sine_3.5deg_2s                  645.7 mm (0.99x of 651.8 mm), chassis -8.5 %
#   sine_3.5deg_4s                  582.2 mm (0.84x of 690.2 mm), chassis -2.6 %
#   ramp                           1.167 deg (0.51x of 2.304 deg), chassis -0.6 %
#   terrain_mild                     66.0 mm (1.00x of 66.0 mm), chassis +0.0 %
#   terrain_mild (seed 1)            53.6 mm (1.00x of 53.6 mm), chassis +0.0 %
#   terrain_mild (seed 2)            68.5 mm (1.00x of 68.5 mm), chassis +0.0 %
#   terrain_medium                  193.6 mm (1.02x of 190.2 mm), chassis +0.1 %
#   terrain_medium (seed 1)         167.1 mm (0.87x of 191.8 mm), chassis +0.5 %
#   terrain_medium (seed 2)         249.1 mm (0.91x of 274.4 mm), chassis +0.1 %
#   terrain_medium (seed 3)         174.8 mm (0.94x of 185.6 mm), chassis -0.4 %
#   terrain_aggressive              150.4 mm (0.63x of 239.6 mm), chassis -1.3 %
#   terrain_aggressive (seed 1)     205.8 mm (1.21x of 169.8 mm), chassis -0.9 %
#   terrain_aggressive (seed 2)     167.0 mm (0.71x of 235.6 mm), chassis -0.3 %
#   terrain_aggressive (seed 3)     176.9 mm (1.00x of 176.7 mm), chassis -0.2 %
#   wing_raise                      111.0 mm (1.00x of 111.0 mm), chassis +0.0 %
# Held-out check (height ratio / chassis roll change): tuned 1.028 / +0.55 %; study style 5 field 1.157 / +0.71 %; study style 5 0.952 / +0.99 %; constant 2.0 A 0.924 / +1.01 %.
