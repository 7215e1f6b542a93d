# Production machine (study style 1): constant damping, no trigger, no inputs needed.
# Load with: controller --ros-args --params-file controller_constant.yaml [-r __ns:=/sprayer1]
# (keyed /**/controller: a controller node in any namespace takes it)
/**/controller:
  ros__parameters:
    style: 'constant'             # trigger style (string): constant = the baseline
    default_current: 0.0          # A per damper: 0 A = 5 kN*s/m, passive like production dampers
    control_rate: 50.0            # Hz, damper command rate
