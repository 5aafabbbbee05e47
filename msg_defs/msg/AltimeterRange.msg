# One laser altimeter (LIDAR) range sample.
std_msgs/Header header            # stamp = measurement time; frame_id = body-fixed frame of the boresight
float64 range                     # [m] measured range along the boresight (NaN if no return)
float64 sigma                     # [m] 1-sigma range noise
geometry_msgs/Vector3 boresight   # unit beam direction in the body-fixed frame
bool valid                        # false when the beam missed the body or the range exceeded the maximum
float64 true_range                # [m] error-free range (truth side, for residual studies; NaN if no return)
