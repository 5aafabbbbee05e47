# State of the small body. The body-fixed frame rotates uniformly about its +z axis
# (maximum moment of inertia) with rate spin_rate relative to inertial space.
std_msgs/Header header               # stamp = simulation time; frame_id = body-fixed frame name
string name                          # body name, e.g. itokawa
string gravity_model                 # point_mass | ellipsoid | polyhedron
float64 gm                           # [m^3/s^2] gravitational parameter
float64 spin_rate                    # [rad/s] rotation rate about body +z
float64 rotation_angle               # [rad] rotation angle of the body frame about +z since the epoch
geometry_msgs/Quaternion orientation # body-fixed -> inertial (pole frame) rotation, scalar-last
