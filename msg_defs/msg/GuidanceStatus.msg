# Guidance state after planning one frame.
std_msgs/Header header
int64 frame                     # lockstep frame index the plan applies to
string mode                     # guidance mode, e.g. gdts_hover, tpbvp_hover, command_table
string zvs_type                 # sign pattern of the eigenvalues of d2J/dr2 at the hover point, e.g. "+,+,-"
float64 altitude_estimate       # [m] estimated altitude along the sensing direction at the frame start
float64 altitude_target         # [m] dead-band centre h0 at the frame start (slides down during a descent)
float64 deadband_half_width     # [m] dead-band half width gamma
float64 predicted_crossing_s    # [s] predicted dead-band crossing time in the frame (NaN if none)
uint32 burns_planned            # number of burns planned in the frame
float64 delta_v_commanded_total # [m/s] cumulative commanded delta-v including open-loop thrust
# command_table mode (Takahashi 2022 §6.1; other modes: row -1, empty source, NaN values)
int32 table_row                 # 0-based row of the next (or locked) event; -1 once completed / other modes
uint32 table_repetition         # 1-based repetition of that row the next burn will be
string event_source             # primary, alternative, backup or contingency ("" if none predicted)
float64 predicted_event_s       # [s] predicted (or locked) event time tau (NaN if none)
float64 event_surface_value     # event function S of the row's primary event at the estimate
                                #   (surface: S(r) [m]; time event: t - tau [s]); NaN if none
bool burn_locked                # tau fixed (lock rule tau - t < dt_image + 2 dt)
bool burn_designed              # the locked burn's delta-v designed (at tau - 2 dt)
bool table_completed            # every row executed its repetitions
uint32 table_burns              # command-table burns designed so far
