# Body-axis fuselage accelerations as the accelerometer package at the pilot
# station reports them (the paper's u-dot ... r-dot, Eq. 3 rows of F x + G u).
# Linear accelerations are kinematic state derivatives, not specific force.
std_msgs/Header header   # stamp = simulation time of step k
uint64 step              # simulator step index k (lockstep handshake key)
float64 u_dot            # longitudinal acceleration [ft/s^2], body x forward
float64 v_dot            # lateral acceleration [ft/s^2], body y right
float64 w_dot            # vertical acceleration [ft/s^2], body z down
float64 p_dot            # roll angular acceleration [rad/s^2]
float64 q_dot            # pitch angular acceleration [rad/s^2]
float64 r_dot            # yaw angular acceleration [rad/s^2]
