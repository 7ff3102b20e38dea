# Robustness: the plant's rotor rows differ from the design model. F rows of
# beta_0'', beta_1c'', beta_1s'' scaled by 1.10 (stiffer, more damped, more
# coupled rotor), G rows by 0.90 (10 % less swashplate effectiveness).
description: rotor coefficients perturbed (F rotor rows x1.10, G rotor rows x0.90)
duration_s: 4.0
simulator:
  rotor: {F_scale: 1.10, G_scale: 0.90}
