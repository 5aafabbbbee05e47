# All laser altimeter (LIDAR) samples of one lockstep frame, in time order (may be empty).
# Samples are stored as parallel arrays (one entry per sample), like sensor_msgs/LaserScan:
# at 2 Hz a 60 s frame holds 120 samples, and arrays serialise ~100x faster than nested messages.
std_msgs/Header header            # stamp = end of the frame; frame_id = body-fixed frame of the boresight
int64 frame                       # lockstep frame index
string sensor                     # sensor name, e.g. lidar
geometry_msgs/Vector3 boresight   # unit beam direction in the body-fixed frame (fixed over the frame)
float64 sigma                     # [m] 1-sigma range noise of every sample
float64[] time_s                  # [s] measurement time of each sample (simulation time)
float64[] range                   # [m] measured range along the boresight (NaN if no return)
bool[] valid                      # false when the beam missed the body or the range exceeded the maximum
float64[] true_range              # [m] error-free range (truth side, for residual studies; NaN if no return)
