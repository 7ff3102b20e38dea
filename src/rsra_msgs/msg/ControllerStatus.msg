# Vibration-controller status, one per control step.
std_msgs/Header header   # stamp = simulation time of the step
uint64 step              # sensor step index k
string mode              # "rotor_and_filter", "full_state" or "filter_only"
bool enabled             # controller switched on (output may still be fading)
float64 fade             # output fade factor, 0 (off) .. 1 (fully on)
string[] filter_names    # e.g. ["z1w", "z2w", "z1q", "z2q", "z1p", "z2p"]
float64[] filter_states  # filter states, same order (units of the filtered channel)
bool saturated           # authority limit active
bool rate_limited        # rate limit active
bool stale               # input watchdog tripped (input age beyond limit)
bool nonfinite_input     # a non-finite input was seen this step and rejected
uint64 stale_events      # count of watchdog trips since start
uint64 nonfinite_events  # count of rejected non-finite inputs since start
float64 compute_time_us  # wall time of the control-law step [us]
