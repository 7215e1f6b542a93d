# Ultrasonic boom heights on /boom/heights, one entry per sensor, ordered left to right
# as seen from the cab facing forward: L2 L1 ... R1 R2 (outer = 2).
# Out of range (no echo) is height NaN and valid false: never a height.

std_msgs/Header header

string[] names          # sensor names, e.g. ["L2", "L1", "R1", "R2"]
float64[] positions     # m, lateral position of each sensor on the boom (y, left positive)
float64[] heights       # m above ground/canopy; NaN when out of range
bool[] valid            # per sensor
float64 target_height   # m, the boom height control target
