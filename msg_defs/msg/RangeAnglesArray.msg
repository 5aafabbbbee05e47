# All feature-camera + LIDAR samples of one lockstep frame, in time order (may be empty).
std_msgs/Header header      # stamp = end of the frame; frame_id = the Hill frame (scenario frame_id)
int64 frame                 # lockstep frame index
string sensor               # sensor name, e.g. feature_camera
RangeAngles[] samples
