# The full LQR (fuselage + rotor + filter feedback) on top of the SAS.
description: RSRA hover, full-state vibration controller on top of the SAS
duration_s: 4.0
controller: {mode: full_state}
