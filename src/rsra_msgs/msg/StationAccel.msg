# Sensed accelerations at the fuselage stations (issue 30: the elastic fuselage's
# accelerometers; rsra_sim.station_sensors). One three-axis package per station, the c.g.
# accelerometer's model (noise, bias, quantisation, averaging, delay) on rigid + elastic motion.
std_msgs/Header header   # stamp = simulation time of step k; frame_id = "stations"
uint64 step              # simulator step index k
string[] stations        # station names (config/fuselage_modes.yaml order), constant over a run
float64[] x              # [ft/s^2] body x forward, one per station
float64[] y              # [ft/s^2] body y right
float64[] z              # [ft/s^2] body z down
