# The flexible aircraft of issue 30 in hover: the blade-element plant with the elastic
# fuselage (config/fuselage_modes.yaml: first vertical and lateral bending, first torsion and
# the second vertical bending near 5/rev) and its five three-axis station accelerometers
# (pilot seat, copilot seat, cabin floor forward and aft, tail gearbox), judged on truth at
# every station (analysis.json "stations"). The paper's controller (FS-LQR sensing the c.g.,
# designed on the plant's own linearisation as hover_blade_element_linearised_gains; the
# paper's own gains do not fly this plant: hover_blade_element is refused), on at 1 s: its
# station table shows what a c.g.-only design does elsewhere (docs/notes/flexible.md, sec. 5).
description: RSRA hover, blade-element plant + elastic fuselage, c.g. controller on at 1 s, every station judged
duration_s: 4.0
seed: 0
clock_mode: lockstep
model_file: blade_element_hover_linearised.yaml   # the paper's FS-LQR (c.g. sensing) designed on this plant's linearisation
simulator:
  plant: blade_element
  elastic_fuselage: {enabled: true}
