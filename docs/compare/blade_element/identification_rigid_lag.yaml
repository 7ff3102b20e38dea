# hover_blade_element_identification with the rigid-lag option (docs/paper-reproduction.md
# section 0): the same 16-s multisine run, the blades rigid in lag, so that the 14-state
# structure of `rsra identify` leaves no rotor state out.
description: RSRA hover on the blade-element plant (rigid-lag option), SAS on, multisine excitation for rsra identify
duration_s: 16.0
vibration_controller: false
simulator:
  plant: blade_element
  blade_element: {overrides: {rotor: {lag: {enabled: false}}}}
  excitation: {enabled: true}
  sensors:
    fuselage_noise_std: {u: 0.0, v: 0.0, w: 0.0, p: 0.0, q: 0.0, r: 0.0, phi: 0.0, theta: 0.0, psi: 0.0}
    blade_flap_noise_std_rad: 0.0
    blade_flap_rate_noise_std_rad_s: 0.0
