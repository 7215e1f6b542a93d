# MR damper command on /damper/command (controller -> bridge / simulator).
# Unpowered MR dampers are passive (about 5 kN*s/m total): 0 A is the fail-safe.

uint8 MODE_DEFAULT = 0
uint8 MODE_TRIGGERED = 1
uint8 MODE_HOLD = 2
uint8 MODE_RAMP = 3
uint8 MODE_FAILSAFE = 4

std_msgs/Header header

float64[4] currents     # A, per damper, each in [0, 2]: left outer, left inner, right inner, right outer
float64 damping_rate    # N*s/m, total boom roll damping rate the currents stand for
uint8 mode              # MODE_*
string trigger          # what raised the rate: "", "wing", "style2".."style6", "skyhook"
