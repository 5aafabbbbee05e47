# The ΔV meter's readings of one lockstep frame: one per burn that ended in it (a burn that
# ends at the frame end is reported in the next frame, once it is known not to continue).
std_msgs/Header header                # stamp = frame end; frame_id = flight frame
int64 frame                           # lockstep frame
string sensor                         # "dv_meter"
DeltaVMeasurement[] measurements      # time ordered by burn start
