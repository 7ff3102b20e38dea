# forward_120kt on calibration (b) (config/blade_element_robust.yaml, fitted so that the paper's gains fly in hover)
description: RSRA 120 kt level flight on blade-element calibration (b), hover vibration controller on at 1 s
duration_s: 4.0
simulator:
  plant: blade_element
  blade_element: {file: blade_element_robust.yaml, overrides: {trim: {speed_kt: 120.0}}}
