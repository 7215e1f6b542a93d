# Controller state on /controller/status, published with every command.

uint8 MODE_DEFAULT = 0
uint8 MODE_TRIGGERED = 1
uint8 MODE_HOLD = 2
uint8 MODE_RAMP = 3
uint8 MODE_FAILSAFE = 4

std_msgs/Header header

uint8 mode                          # trigger state, DamperCommand.MODE_*
string style                        # active style: constant, wing, 2..6, skyhook
string active_trigger               # trigger holding the rate up now, "" when none
bool failsafe                       # true: default current because an input is stale or invalid
string failsafe_reason              # which input and why, "" when not in fail-safe

float64 terrain_severity            # rad/s, rolling StDev of filtered chassis roll rate
bool severity_gate_open             # chassis triggers enabled by the severity gate
float64 chassis_roll_rate_filtered  # rad/s, as the triggers see it
float64 boom_rate_to_ground_filtered  # rad/s, chassis roll rate + boom roll rate, filtered

float64 current                     # A, commanded per damper
float64 duty_cycle                  # share of control periods with the rate raised since start

uint32 trigger_count                # rising edges default -> triggered
uint32 failsafe_count               # entries into fail-safe
uint32 messages_received
uint32 messages_rejected            # invalid values or stamps going backwards

# Style 'estimated' only (NaN for the other styles): the estimator's lag-compensated values
float64 est_chassis_roll            # rad
float64 est_chassis_roll_rate       # rad/s
float64 est_boom_angle_to_ground    # rad, chassis roll + boom relative roll
float64 est_boom_rate_to_ground     # rad/s
bool est_mode_gate_open             # the mode term may act: estimate usable, its terrain gate open
