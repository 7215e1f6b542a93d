# The 30 m test machine with the study's recommended upgrade: a 100 Hz IMU for chassis roll
# and roll rate instead of the 10 Hz GPS (docs/field_figures.md, sensors). Everything else is
# config/machine_30m.yaml. Select it with machine:=30m_imu (sim node) or Case(machine='30m_imu').
name: 30m_imu
extends: 30m
parameters:
  imu_enabled: {value: true, unit: '-', source: measured (docs/field_figures.md recommended upgrade, 100 Hz IMU instead of the 10 Hz GPS)}
