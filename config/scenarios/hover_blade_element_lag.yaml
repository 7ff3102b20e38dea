# Kept for the round-2 notes that name it (docs/notes/blade.md): since issue 19 the lag hinge
# and damper are the default rotor, so this scenario is hover_blade_element with the lag
# switch written out (rigid lag: rotor.lag.enabled false).
description: RSRA hover on the blade-element plant, lag hinges written out (the default since issue 19), SAS + vibration controller on at 1 s
duration_s: 4.0
seed: 0
clock_mode: lockstep
simulator: {plant: blade_element, blade_element: {overrides: {rotor: {lag: {enabled: true}}}}}
