# issue 30 at 120 kt: forward_120kt (blade-element plant trimmed at 120 kt, the hover
# controller on at 1 s) with the elastic fuselage and its station accelerometers.
description: RSRA 120 kt, blade-element plant + elastic fuselage, hover controller on at 1 s, every station judged
duration_s: 4.0
simulator:
  plant: blade_element
  blade_element: {overrides: {trim: {speed_kt: 120.0}}}
  elastic_fuselage: {enabled: true}
