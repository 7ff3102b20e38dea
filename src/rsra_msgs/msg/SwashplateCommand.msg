# Swashplate and tail-rotor command (the paper's u, Eq. 5): an increment about
# trim from one source, or (source "applied") the total the plant received.
std_msgs/Header header   # stamp = simulation time of the sensor step it answers
uint64 step              # sensor step index k this command answers
string source            # "sas", "vibration_controller", "replay", "echo" or "applied"
float64 b1s              # longitudinal cyclic B1s [rad]
float64 theta_c          # main-rotor collective theta_C [rad]
float64 a1s              # lateral cyclic A1s [rad]
float64 theta_tr         # tail-rotor collective theta_TR [rad]
bool saturated           # an authority limit clipped at least one channel
bool rate_limited        # a rate limit clipped at least one channel
bool stale_hold          # inputs stale or invalid: output is fading to zero
