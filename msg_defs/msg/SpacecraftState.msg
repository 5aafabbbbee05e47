# Truth state of one spacecraft in the small-body-fixed rotating frame (header.frame_id).
std_msgs/Header header                    # stamp = simulation time of the state
string spacecraft                         # spacecraft name, e.g. sc1
geometry_msgs/Point position              # [m] relative to the body centre of mass
geometry_msgs/Vector3 velocity            # [m/s] relative to the rotating frame
geometry_msgs/Vector3 thrust_acceleration # [m/s^2] thrust acceleration applied at this instant (with execution errors)
float64 jacobi_constant                   # [m^2/s^2] J = |v|^2/2 - w^2 (x^2+y^2)/2 - U(r) - T.r (Broschart Eq. 2.15); T = open-loop thrust
float64 delta_v_total                     # [m/s] integral of |thrust acceleration| since the start (Broschart Eq. 5.39)
float64 altitude                          # [m] distance to the surface along -r (radial), NaN if not computed
bool in_contact                           # true if the spacecraft is inside the shape (impact)
