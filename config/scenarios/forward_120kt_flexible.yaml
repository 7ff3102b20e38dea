# issue 30 at 120 kt: forward_120kt (blade-element plant trimmed at 120 kt, the hover
# controller designed on the plant's hover linearisation on at 1 s, as
# forward_120kt_linearised_gains) with the elastic fuselage and its station accelerometers.
description: RSRA 120 kt, blade-element plant + elastic fuselage, hover controller on at 1 s, every station judged
duration_s: 4.0
model_file: blade_element_hover_linearised.yaml   # the paper's FS-LQR (c.g. sensing) designed on this plant's linearisation
simulator:
  plant: blade_element
  blade_element: {overrides: {trim: {speed_kt: 120.0}}}
  elastic_fuselage: {enabled: true}
