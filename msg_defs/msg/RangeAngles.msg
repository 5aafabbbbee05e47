# One feature-camera + LIDAR sample (Vetrisano 2016 §3.12.1-3.12.2; notes §3.1-3.2, §3.7):
# the camera's line of sight through the centroid of the visible surface features, as
# azimuth / elevation in the asteroid Hill frame, and the LIDAR range along that line to the
# surface point it hits (not to the centre of mass). Measured values carry white noise plus
# constant biases; the filter is told only the 1-sigma noise (biases are unmodelled errors).
std_msgs/Header header      # stamp = measurement time; frame_id = the Hill frame (scenario frame_id)
float64 time_s              # [s] measurement time (simulation time, exact)
float64 range               # [m] measured range to the surface along the centroid line of sight
float64 azimuth             # [rad] measured atan2(l_y, l_x) of the line of sight l, Hill axes, in [-pi, pi)
float64 elevation           # [rad] measured atan2(l_z, sqrt(l_x^2 + l_y^2)), in [-pi/2, pi/2]
bool valid                  # false when no feature was visible (measured values NaN)
float64 true_range          # [m] error-free range (truth side, for residual studies)
float64 true_azimuth        # [rad] error-free azimuth
float64 true_elevation      # [rad] error-free elevation
float64 range_sigma         # [m] 1-sigma range noise the sensor advertises
float64 angle_sigma         # [rad] 1-sigma noise of each angle the sensor advertises
