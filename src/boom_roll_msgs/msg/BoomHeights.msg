# Ultrasonic boom heights on /boom/heights, one entry per sensor, ordered left to right
# as seen from the cab facing forward: L2 L1 ... R1 R2 (outer = 2).
# Out of range is REP 117: +inf no echo (beyond max range), -inf too close (below min
# range), NaN invalid (sensor error); valid false for all three, never a height.

std_msgs/Header header

string[] names          # sensor names, e.g. ["L2", "L1", "R1", "R2"]
float64[] positions     # m, lateral position of each sensor on the boom (y, left positive)
float64[] heights       # m above ground/canopy; +inf / -inf / NaN (REP 117) when missing
bool[] valid            # per sensor
float64 target_height   # m, the boom height control target
