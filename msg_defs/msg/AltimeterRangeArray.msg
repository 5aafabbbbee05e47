# All altimeter samples of one lockstep frame, in time order (may be empty).
std_msgs/Header header     # stamp = end of the frame
int64 frame                # lockstep frame index
string sensor              # sensor name, e.g. lidar
AltimeterRange[] samples
