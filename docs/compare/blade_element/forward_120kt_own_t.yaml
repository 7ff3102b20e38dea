# As hover_own_t.yaml at 120 kt (the plant trims itself at 120 kt). First:
#   rsra identify-t --scenario forward_120kt --out runs/T_be_120kt.yaml
description: 120 kt on the blade-element plant, HHC on the plant's own identified T at 120 kt
duration_s: 6.67
seed: 0
clock_mode: lockstep
simulator:
  plant: blade_element
  blade_element: {overrides: {trim: {speed_kt: 120.0}}}
controller_type: hhc
hhc: {t_file: runs/T_be_120kt.yaml}
