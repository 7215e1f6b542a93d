# Boom roll and wing cylinders on /boom/state.
# Boom roll is the angle of the boom RELATIVE TO THE CHASSIS (center-frame potentiometer),
# same sign convention as chassis roll (positive lowers the right wing), so
#   boom angle to ground       = chassis roll      + boom roll
#   boom roll rate to ground   = chassis roll_rate + boom roll_rate

std_msgs/Header header

float64 roll                        # rad, relative to the chassis
float64 roll_rate                   # rad/s, relative; NaN when not measured
float64 left_cylinder_extension     # m, left wing cylinder (string pot); larger = wing raised
float64 left_cylinder_rate          # m/s, positive raising; NaN when not measured
float64 right_cylinder_extension    # m, right wing cylinder
float64 right_cylinder_rate         # m/s, positive raising; NaN when not measured

bool roll_valid                     # false: potentiometer reading not available
bool cylinders_valid                # false: a string pot reading not available
