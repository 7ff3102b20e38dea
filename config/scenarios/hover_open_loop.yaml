# Baseline: the same hover run without the vibration controller (SAS only).
description: RSRA hover, SAS only (no vibration controller)
duration_s: 4.0
vibration_controller: false
