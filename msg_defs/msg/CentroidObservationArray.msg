# All centroid-camera images of one lockstep frame, in time order (may be empty).
std_msgs/Header header      # stamp = end of the frame; frame_id = the flight frame (scenario frame_id)
int64 frame                 # lockstep frame index
string sensor               # sensor name, e.g. centroid_camera
float64 fov_rad             # [rad] full field of view of the camera
CentroidObservation[] samples
