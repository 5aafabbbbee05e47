# Truth trajectory of one spacecraft over one lockstep frame, as knots of a
# piecewise quintic Hermite interpolant (position, velocity, acceleration at each knot).
# Knots include every integrator step and every thrust on/off time, so the interpolant
# is exact at discontinuities of the acceleration (duplicate knot times mark them:
# the first of a pair is the left limit, the second the right limit).
# Frame of all vectors: header.frame_id (small-body-fixed rotating frame).
std_msgs/Header header     # stamp = start of the frame
int64 frame                # lockstep frame index
string spacecraft          # spacecraft name, e.g. sc1
float64[] time_s           # [s] knot times, non-decreasing, simulation time
float64[] position         # [m] N x 3, row-major, relative to the body centre of mass
float64[] velocity         # [m/s] N x 3, relative to the rotating frame
float64[] acceleration     # [m/s^2] N x 3, total acceleration in the rotating frame
