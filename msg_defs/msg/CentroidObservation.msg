# One centroid-camera image (Takahashi 2022 §5.1, Eq. 5.1; notes takahashi_2022 §2.1): the
# direction from the spacecraft to the body's centroid, Y1 = -r_hat, and the apparent size
# Y2 = R/r (body mean radius over range), with the noise of Eq. 5.5,
# sigma_theta = IFOV sqrt(1 + (r_ref/r)^2). Invalid when the body overfills the field of view
# (r tan(FOV/2) < R, Eq. 5.6): measured values NaN, valid = false.
std_msgs/Header header              # stamp = image time; frame_id = the flight frame (Hill frame)
float64 time_s                      # [s] image time (simulation time, exact)
geometry_msgs/Vector3 direction     # measured unit vector -r_hat, spacecraft to body centre (flight-frame axes)
float64 apparent_size               # [rad] measured R / r
bool valid                          # false when the body overfills the field of view (measured values NaN)
geometry_msgs/Vector3 true_direction  # error-free -r_hat (truth side, for residual studies)
float64 true_apparent_size          # [rad] error-free R / r
float64 sigma_theta                 # [rad] 1-sigma of each tangent-plane angle of direction and of apparent_size
float64 body_radius                 # [m] the body radius R the size refers to
string label                        # why it was taken: "" on the regular grid, else the request's label (e.g. "tau-2dt")
