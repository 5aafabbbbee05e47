# State of the small body. The body-fixed frame rotates uniformly about its own +z axis
# (maximum moment of inertia, the pole) with rate spin_rate relative to inertial space. In a
# Hill-frame scenario with a pole (body.pole_longitude_deg/latitude_deg) that axis is not the
# Hill z axis: orientation then carries R_HB(t), body-fixed -> Hill.
std_msgs/Header header               # stamp = simulation time; frame_id = body-fixed frame name
string name                          # body name, e.g. itokawa
string gravity_model                 # point_mass | ellipsoid | polyhedron
float64 gm                           # [m^3/s^2] gravitational parameter
float64 spin_rate                    # [rad/s] rotation rate about body +z
float64 rotation_angle               # [rad] rotation angle of the body frame about +z since the epoch
geometry_msgs/Quaternion orientation # body-fixed -> flight frame (inertial pole frame, or Hill), scalar-last
