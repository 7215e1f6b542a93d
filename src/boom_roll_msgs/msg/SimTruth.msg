# Simulator ground truth on /sim/truth: no noise, no range limits, no latency.

std_msgs/Header header

float64 chassis_roll            # rad, to ground
float64 chassis_roll_rate       # rad/s
float64 boom_roll               # rad, relative to the chassis
float64 boom_roll_rate          # rad/s, relative
float64 boom_angle_to_ground    # rad, chassis_roll + boom_roll
float64 boom_rate_to_ground     # rad/s

string[] sensor_names           # same order as /boom/heights
float64[] heights               # m, true height above the ground profile under each sensor
float64 target_height           # m

float64 left_wing_angle         # rad, wing fold angle about its hinge, positive raised
float64 right_wing_angle        # rad
float64 left_cylinder_extension # m
float64 right_cylinder_extension # m

float64 damper_current          # A, per damper, as applied by the plant
float64 damping_rate            # N*s/m, total, as applied
float64 damper_force            # N, total damper force (positive resists positive relative roll rate)
float64 roll_stop_torque        # N*m, roll stop contact torque on the boom (0 when free)
float64 ground_left_wheel       # m, ground height under the left wheel track
float64 ground_right_wheel      # m, ground height under the right wheel track
