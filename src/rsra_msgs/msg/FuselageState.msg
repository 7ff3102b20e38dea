# Fuselage rigid-body perturbation state about hover trim: what the SAS senses.
std_msgs/Header header   # stamp = simulation time of step k
uint64 step              # simulator step index k
float64 u                # body x velocity perturbation [ft/s]
float64 v                # body y velocity perturbation [ft/s]
float64 w                # body z velocity perturbation [ft/s]
float64 p                # roll rate [rad/s]
float64 q                # pitch rate [rad/s]
float64 r                # yaw rate [rad/s]
float64 phi              # roll attitude perturbation [rad]
float64 theta            # pitch attitude perturbation [rad]
float64 psi              # heading perturbation [rad] (integral of r)
