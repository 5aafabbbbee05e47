# One optical navigation observation: direction from the body centre of mass to the
# spacecraft as derived from a NAVCAM image (centroid / landmark solution), in the body-fixed frame.
std_msgs/Header header            # stamp = image time; frame_id = body-fixed frame
geometry_msgs/Vector3 direction   # unit vector body centre -> spacecraft, measured
float64 sigma                     # [rad] 1-sigma angular noise per axis (isotropic, tangent plane)
bool valid                        # false if the body was not imaged
geometry_msgs/Vector3 true_direction  # error-free unit vector (truth side, for residual studies)
