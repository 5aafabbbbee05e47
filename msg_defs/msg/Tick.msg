# Lockstep frame start, published by the clock master (truth_sim) on /gnc/tick.
# Frame 0 is the zero-length initialisation frame [t0, t0]; frame k >= 1 covers
# (t_start_s, t_end_s]. Every lockstep node acknowledges each frame on /gnc/ack.
int64 frame          # frame index (0 = initialisation frame)
float64 t_start_s    # [s] simulation time at the start of the frame (since scenario epoch)
float64 t_end_s      # [s] simulation time at the end of the frame
bool final           # true for the last frame of the run; nodes exit after acknowledging it
