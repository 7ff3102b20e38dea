# Truth channel of the fuselage stations (judging only; never a controller input): the exact
# rigid + elastic accelerations over M equal parts of step k (rsra_sim.elastic_fuselage).
std_msgs/Header header   # stamp = t_k, the start of the step the samples cover
uint64 step              # simulator step index k
float64 sample_period_s  # dt / points [s]
uint32 points            # M samples per step
string[] stations        # station names, constant over a run
float64[] x              # [ft/s^2] points x stations values, sample-major: x[j * S + s]
float64[] y              # [ft/s^2]
float64[] z              # [ft/s^2]
float64[] mean           # [ft/s^2] exact step means, 3 per station: x, y, z of station s at 3 s
