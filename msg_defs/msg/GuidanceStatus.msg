# Guidance state after planning one frame.
std_msgs/Header header
int64 frame                     # lockstep frame index the plan applies to
string mode                     # guidance mode: gdts_hover or sliding_descent
string zvs_type                 # sign pattern of the eigenvalues of d2J/dr2 at the hover point, e.g. "+,+,-"
float64 altitude_estimate       # [m] estimated altitude along the sensing direction at the frame start
float64 altitude_target         # [m] dead-band centre h0 at the frame start (slides down during a descent)
float64 deadband_half_width     # [m] dead-band half width gamma
float64 predicted_crossing_s    # [s] predicted dead-band crossing time in the frame (NaN if none)
uint32 burns_planned            # number of burns planned in the frame
float64 delta_v_commanded_total # [m/s] cumulative commanded delta-v including open-loop thrust
