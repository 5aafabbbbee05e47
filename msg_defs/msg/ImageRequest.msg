# Images guidance asks the camera to take, besides its regular grid (Takahashi 2022 §6.1.2:
# at tau - 2 dt, tau - dt and tau + dt around each locked burn time tau). One message per
# lockstep frame (possibly empty), sent with the thrust command for the same frame: the camera
# takes each requested image in the frame whose interval (t_start, t_end] holds its time.
std_msgs/Header header
int64 frame                 # lockstep frame the request is issued for (= the thrust command's)
float64[] times_s           # [s] requested image epochs, new requests only (each sent once)
string[] labels             # one per time, e.g. "tau-2dt", "tau-dt", "tau+dt"
