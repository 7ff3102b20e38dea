# Rotor-state feedback dropped: the controller feeds back filter states only.
# The paper's nonlinear simulation went unstable this way (roll channel); on
# this linear plant with its SAS the eigenvalues decide (see README).
description: RSRA hover, vibration controller with filter-state feedback only
duration_s: 4.0
controller: {mode: filter_only}
