# One constant-acceleration thrust arc, in addition to the open-loop acceleration.
float64 start_time_s                 # [s] simulation time at which the burn starts
float64 duration_s                   # [s] burn duration
geometry_msgs/Vector3 acceleration   # [m/s^2] commanded thrust acceleration, body-fixed frame
