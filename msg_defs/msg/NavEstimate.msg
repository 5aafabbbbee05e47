# Navigation filter output at the end of a lockstep frame (header.stamp), in the
# body-fixed frame header.frame_id.
std_msgs/Header header
int64 frame                    # lockstep frame index
string filter_type             # estimator name, e.g. ekf
string[] state_names           # names of the state elements, e.g. x, y, z, vx, vy, vz
float64[] state                # state vector, SI units (m, m/s, ...)
float64[] covariance           # n x n row-major covariance of the state, SI units squared
# Innovation statistics of the updates made in this frame, one entry per scalar/vector update
string[] update_sensor         # sensor of each update
float64[] update_time_s        # [s] measurement time of each update
float64[] update_nis           # normalised innovation squared of each update
uint32[] update_dof            # dimension of each innovation
bool[] update_accepted         # false if rejected by the gate (or invalid / NaN)
# Cumulative counts per sensor since the start of the run
string[] sensor_names
uint64[] accepted_count
uint64[] rejected_gate_count   # rejected by innovation gating
uint64[] rejected_invalid_count # rejected as invalid (NaN, no return, flagged invalid)
