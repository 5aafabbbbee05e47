# Thrust commands for one lockstep frame, from guidance to the truth simulator (the actuators).
std_msgs/Header header                        # stamp = time of issue; frame_id = body-fixed frame
int64 frame                                   # lockstep frame the commands apply to
float64 t_start_s                             # [s] start of that frame
float64 t_end_s                               # [s] end of that frame
geometry_msgs/Vector3 open_loop_acceleration  # [m/s^2] constant acceleration held over the whole frame
ThrustBurn[] burns                            # dead-band or manoeuvre burns inside the frame, time ordered
