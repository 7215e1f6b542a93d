# Chassis attitude and motion on /chassis/state.
# REP 103 body frame: x forward, y left, z up; positive roll lowers the right side.
# header.stamp is the time the sample arrived (CAN frame timestamp or sim time);
# sensor latency (GPS) is in the value, not the stamp, as on the real bus.

uint8 SOURCE_UNKNOWN = 0
uint8 SOURCE_GPS = 1
uint8 SOURCE_IMU = 2

std_msgs/Header header

float64 roll        # rad, chassis roll to ground (gravity)
float64 roll_rate   # rad/s; NaN when the source gives no rate (the controller then differentiates roll)
float64 pitch       # rad, positive nose down (REP 103)
float64 yaw_rate    # rad/s, positive turning left
float64 speed       # m/s, travel speed over ground

uint8 source        # SOURCE_*
bool valid          # false: the sensor flagged not-available/error; do not use the values
