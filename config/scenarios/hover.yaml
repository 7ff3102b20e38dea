# The paper's hover case (Figs. 4-10): SAS on, vibration controller feeding back
# rotor and filter states, switched on at 1 s.
description: RSRA hover, SAS + vibration controller (rotor and filter feedback) on at 1 s
duration_s: 4.0
seed: 0
clock_mode: lockstep
