# The HHC against the FS-LQR on the calibrated blade-element plant (docs/paper-reproduction.md
# section 7): hover_blade_element, 1 s + 20 revolutions, the HHC flying the T identified on this
# plant itself. First, from the repository root:
#   rsra identify-t --scenario hover_blade_element --out runs/T_be_hover.yaml
description: hover on the blade-element plant, HHC on the plant's own identified T
duration_s: 6.67
seed: 0
clock_mode: lockstep
simulator: {plant: blade_element}
controller_type: hhc
hhc: {t_file: runs/T_be_hover.yaml}
