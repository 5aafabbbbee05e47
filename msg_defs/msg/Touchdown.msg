# First contact of one spacecraft with the small-body surface (truth), small-body-fixed rotating
# frame (header.frame_id). Published once, in the last frame of a run that ends by touchdown.
std_msgs/Header header                    # stamp = touchdown time (simulation time)
string spacecraft                         # spacecraft name, e.g. sc1
float64 time_s                            # [s] touchdown time: bisection of the signed radial altitude on the frame's quintic Hermite knots to < 0.1 mm
geometry_msgs/Point position              # [m] contact point (within 0.1 mm of the surface)
geometry_msgs/Vector3 normal              # outward unit surface normal at the contact point
geometry_msgs/Vector3 velocity            # [m/s] velocity relative to the rotating surface
float64 normal_speed                      # [m/s] velocity . normal (negative: into the surface)
float64 tangential_speed                  # [m/s] |velocity - (velocity . normal) normal|
float64 speed                             # [m/s] |velocity|
bool has_target                           # true if guidance aimed at a surface point
geometry_msgs/Point target                # [m] that aim point (descent: the start point's sub-point along the boresight)
float64 miss_distance                     # [m] |position - target|; NaN without a target
