# One burn as the ΔV meter measured it: the accelerometers integrated over the burn, and the
# burn time (Takahashi 2022 §5.1, Eq. 5.9). A burn is one thrust arc, or several executed arcs
# joined across frame boundaries (gnc_nodes.models.burn_assembly). The open-loop acceleration
# is not part of it (a DC acceleration is not measured).
std_msgs/Header header                # stamp = burn end (measurement complete); frame_id = flight frame of the vectors
float64 start_time_s                  # [s] burn start: first thrust-on instant of the executed arcs (truth)
float64 duration_s                    # [s] burn duration: last thrust-off minus start_time_s (truth)
float64 burn_time_s                   # [s] measured burn time tau (true tau + N(0, burn_time_sigma^2))
float64 true_burn_time_s              # [s] true tau = start_time_s + duration_s / 2, the burn's mid time
geometry_msgs/Vector3 delta_v         # [m/s] measured ΔV
geometry_msgs/Vector3 true_delta_v    # [m/s] executed ΔV: sum of acceleration x duration of the burn's arcs
float64 delta_v_sigma                 # [m/s] 1-sigma of the measured ΔV, per axis (isotropic)
float64 burn_time_sigma               # [s] 1-sigma of the measured burn time
int32 arcs                            # executed arcs joined into this burn (> 1: it crossed a frame boundary)
bool valid                            # the meter produced a reading
