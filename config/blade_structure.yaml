# Structural properties of one main-rotor blade for the rotating-beam modes
# (rsra_sim.blade_element.blade_structure; issue 30). Read by the fan plot
# (python -m rsra_tools.studies.fan_plot) and by the blade-element plant when its elastic
# modes are on (`elastic:` in the blade-element config; rsra_sim.blade_element.modal;
# docs/notes/flexible.md section 5). `modes:` below is the fan plot's; the plant keeps
# `elastic.flap_modes` / `elastic.lag_modes` of its own config.
# Units: ft, lb, slug, rad. Validated on load; unknown keys are refused, bad ones named.
#
# The mass per length is NOT set here: it is the plant's own blade (config/blade_element.yaml:
# Lock number, radius, rotor.blade_mass_taper, the hinge offset derived from
# rotor.flap_frequency_per_rev), so the rigid flap and lag modes of the beam are the plant's.
# The hinge springs are the plant's (rotor.flap_spring_ft_lb_rad, rotor.lag.spring_ft_lb_rad).
#
# Bending stiffness: CLASS VALUES, not an S-61 table (no published S-61/SH-3 stiffness
# distribution was found in the sources searched). Magnitude of the aluminium D-spar /
# UH-60A-class articulated blades of this size: flapwise EI of order 1-3e7 lb in^2
# (0.7-2e5 lb ft^2) over the mid span, chordwise about 20-40 times that (trailing-edge pockets
# on the spar), stiffer at the root cuff, softer at the tip cap (class: Johnson, Rotorcraft
# Aeromechanics, 2013, ch. 9 and 16 on blade frequencies; Bramwell, Helicopter Dynamics, 2nd
# ed., ch. 7). The rotating frequencies they give are compared in docs/notes/flexible.md with
# the published articulated-rotor class (first elastic flap 2.5-2.9/rev, lag 4-5/rev); that
# comparison is a plausibility check, not evidence (the values were chosen in that class).
# Table stations are r/R from the shaft; the beam runs from the hinge (e/R ~ 0.048) to the tip
# and interpolates linearly between stations.
flap:
  r_over_R:  [0.0,   0.15,  0.25,  0.90,  1.00]
  ei_lb_ft2: [600000.0, 300000.0, 160000.0, 160000.0, 80000.0]
lag:
  r_over_R:  [0.0,    0.15,  0.25,   0.90,   1.00]
  ei_lb_ft2: [1.2e+7, 6.0e+6, 4.5e+6, 4.5e+6, 2.0e+6]
modes:
  flap: 4            # modes kept, the rigid flap first
  lag: 3             # the rigid lag first
elements: 40         # FE elements over the span (the table stations are added as nodes)
fan_plot:
  omega_fraction_max: 1.1   # 0..110 % of the rotor speed
  points: 23
