# rsra_sim simulator settings (loaded by rsra_sim.settings.load_simulator_settings).
# Every key is required and validated; unknown keys are refused. Units: ft, s, rad
# (per-second rates rad/s). See src/rsra_sim/PHYSICS.md for the physics.

step_rate_hz: 500            # plant/SAS/controller step rate [Hz]; 1000 works too

# linear: the paper's 14-state model (exact ZOH, airloads below).
# blade_element: the nonlinear blade-element plant (src/rsra_sim/PHYSICS_BLADE_ELEMENT.md);
# it uses blade_element.file, starts from its own periodic trim (initial_state.mode and the
# rotor/airloads sections below do not apply; omega_scale does) and takes u about its trim.
plant: linear
blade_element:
  file: ""                   # empty = config/blade_element.yaml
  overrides: {}              # merged into that file (e.g. {inflow: {harmonic_scale: 0}})

initial_state:
  # rest: x = 0.  forced_steady_state: start on the periodic response of the bare plant to the
  # airloads (no rotor start-up transient; vibration present from t = 0 as in the paper's Fig. 4).
  mode: forced_steady_state
  offset: {}                 # model state -> value added at t = 0, e.g. {phi: 0.02}

rotor:
  azimuth0_rad: 0.0          # blade-1 azimuth at t = 0 [rad]
  omega_scale: 1.0           # plant rotor speed / design Omega (1.02 = "rotor speed 2 % off")
  kinematic_terms: true      # move the rotor-on-rotor block of F (kinematic, centrifugal, rotor aero) to the plant speed
  F_scale: 1.0               # factor on the rotor rows (beta_0'', beta_1c'', beta_1s'') of F
  G_scale: 1.0               # factor on the same rows of G

airloads:
  # Higher MBC coordinates (beta_2c, beta_2s for N = 5): uncoupled blade flap equation
  # beta'' + c beta' + k beta = f with c, k from the model's beta_0 row.
  flap_damping_1_s: 35.5
  flap_stiffness_1_s2: 597.0
  # Flap forcing per blade, f_i = sum cos*cos(h psi_i) + sin*sin(h psi_i) [rad/s^2].
  # Calibrated (rsra_sim.calibration.calibrate_airloads, SAS on, design Omega) to the
  # steady-state fuselage levels: 5/rev p_dot 0.026 rad/s^2 (1.49 deg/s^2, the paper's
  # Fig. 4a), q_dot 0.0020 rad/s^2 (0.115 deg/s^2), w_dot 0.30 ft/s^2 (0.009 g); 10/rev
  # 0.4 x each. The paper gives no pitch or vertical level; these were chosen so that,
  # with this model's 5/rev control effectiveness, cancelling them takes cyclic of the
  # paper's order (A1s 0.18 deg, B1s 0.14 deg, theta_C 0.30 deg; the paper: A1s about
  # 0.1 deg). Pitch is the expensive channel here: 0.57 deg/s^2 of 5/rev q_dot would
  # need 0.8 deg of A1s. Phases as found by the first calibration (p_dot 0 deg,
  # q_dot 57 deg, w_dot -29 deg at 5/rev, reference blade azimuth 0).
  flap:
    - {harmonic: 4,  cos: -1.5214, sin: -0.5233}
    - {harmonic: 5,  cos:  0.5,    sin:  0.2}
    - {harmonic: 6,  cos:  0.2648, sin: -0.5938}
    - {harmonic: 9,  cos: -1.3991, sin:  0.8248}
    - {harmonic: 10, cos:  0.2,    sin:  0.1}
    - {harmonic: 11, cos: -0.0198, sin: -0.1631}
  # Vertical hub shear per blade into w_dot (+ down) [ft/s^2]; summed over the N blades.
  hub_shear:
    - {harmonic: 5,  cos: 0.0500, sin:  0.0297}
    - {harmonic: 10, cos: 0.0082, sin: -0.0225}

elastic_fuselage:            # issue 30: fuselage modes + station accelerometers (docs/notes/flexible.md)
  enabled: false             # off: the plant and its bag are today's, bit for bit
  file: ""                   # empty = config/fuselage_modes.yaml
  frequencies_hz: {}         # mode name -> retuned frequency [Hz], e.g. {vertical_bending_2: 17.0}

sensors:
  # Realistic by default: every headline figure is judged on the truth channel with these
  # sensors in the loop (config/scenarios/hover_ideal_sensors.yaml switches the errors off).
  truth_points: 8            # M exact acceleration samples per step on /rsra/truth/accel (8..64)
  accelerometer:
    # mean_over_step: the mean over the step that just ended (integrating accelerometer / IMU
    # delta-velocity output; exact for any plant). anti_alias: 2nd-order low-pass, sampled.
    sampling: mean_over_step
    anti_alias: {cutoff_hz: 100.0, damping: 0.7071}   # used when sampling: anti_alias
    # One-sided noise density [ft/s^2/sqrt(Hz), rad/s^2/sqrt(Hz)]; per-sample std is
    # density * sqrt(rate/2). Linear: 3 ug/sqrt(Hz) = 9.7e-5 ft/s^2/sqrt(Hz), the quartz-flexure
    # servo accelerometer of flight-test vibration surveys (Q-Flex QA-3000 class: < 70 ug rms
    # over 10-500 Hz, i.e. < 3.2 ug/sqrt(Hz)). Angular accelerations from pairs of them:
    # roll across the cabin, 10 ft apart (sqrt(2) 9.7e-5 / 10 = 1.4e-5); pitch and yaw from
    # the nose and tail, 40 ft apart (3.4e-6).
    noise_density: {u_dot: 9.7e-5, v_dot: 9.7e-5, w_dot: 9.7e-5,
                    p_dot: 1.4e-5, q_dot: 3.4e-6, r_dot: 3.4e-6}
    # Residual bias after calibration: 50 ug linear, and through the same pairs for angular.
    bias: {u_dot: 0.0016, v_dot: -0.0016, w_dot: 0.0016, p_dot: 2.3e-4, q_dot: -5.7e-5, r_dot: 5.7e-5}
    # 16-bit conversion: +/-2 g linear (LSB 0.00196 ft/s^2); angular +/-2 rad/s^2 (6.1e-5).
    quantisation: {u_dot: 0.00196, v_dot: 0.00196, w_dot: 0.00196,
                   p_dot: 6.1e-5, q_dot: 6.1e-5, r_dot: 6.1e-5}
    delay_steps: 0           # transport delay [steps] on top of the half-step of averaging
    # Where the package sits relative to the c.g. [ft], body axes (x fwd, y right, z down).
    # Default the c.g., where the design model's accelerations are. The paper aims at the
    # pilot station ("vibration control at the pilot station"): hover_pilot_station puts the
    # package about 20 ft forward of the c.g. (an estimate for the RSRA's 70-ft fuselage).
    location_ft: {x: 0.0, y: 0.0, z: 0.0}
    frame_id: cg
  # Fuselage state sensors (the SAS's inputs), white per-sample std at the step rate:
  # tactical-grade rate gyros, 0.0005 rad/s = 0.03 deg/s (0.0013 deg/s/sqrt(Hz) at 500 Hz);
  # attitude from the AHRS, 0.006 deg; INS/air-data velocity 0.1 ft/s.
  fuselage_noise_std: {u: 0.1, v: 0.1, w: 0.1, p: 0.0005, q: 0.0005, r: 0.0005,
                       phi: 0.0001, theta: 0.0001, psi: 0.0002}
  # Blade flap sensors (the rotor-state feedback): angle 0.006 deg (an RVDT read at 16 bits
  # over +/-30 deg has a 0.001-deg LSB), rate 0.001 rad/s from the filtered angle. These set
  # the roll floor: the rotor-state gains carry their noise straight into A1s and B1s
  # (with 0.0003 rad the 5/rev roll floor drops to about 37 dB).
  blade_flap_noise_std_rad: 0.0001
  blade_flap_rate_noise_std_rad_s: 0.001
  # Rotor azimuth encoder on the main-rotor shaft: RotorState.azimuth (what the flight computer
  # reads: the azimuth-domain filters, the HHC's demodulation, the blade angles' MBC transform)
  # is the centre of the count the blade-1 azimuth is in; the plant keeps the exact azimuth.
  # 4096 counts (12 bits, 0.088 deg): a resolver on the mast read by a resolver-to-digital
  # converter at its common 12-bit setting (an assumed class, not a sourced RSRA part). At
  # 10 bits the per-step increment (7.2 counts at 500 Hz) jitters by up to 14 % and the
  # azimuth filters' command noise lowers the w_dot figure at Omega -3 % from 51 to >= 45 dB
  # (docs/notes/filter_domain.md). 0 = the exact azimuth.
  azimuth_counts_per_rev: 4096

actuation:
  trim_rad:         {B1s: 0.0, theta_C: 0.0, A1s: 0.0, theta_TR: 0.0}   # perturbation model: 0
  authority_rad:    {B1s: 0.1, theta_C: 0.1, A1s: 0.1, theta_TR: 0.1}   # |u - trim| limit
  rate_limit_rad_s: {B1s: 2.0, theta_C: 2.0, A1s: 2.0, theta_TR: 2.0}
  actuator_lag: {enabled: false, time_constant_s: 0.02}   # paper: perfect actuators
  sources: [sas, vibration_controller]
  stale_after_steps: 5       # older last-valid command -> stale
  stale_decay_time_s: 0.05   # stale/non-finite source: last valid value decays with this tau
  # The link on the command path, modelled (rsra_sim.link): each command is delayed by
  # latency_s + jitter_s * U (U uniform in [0, 1), drawn from seed, source and step), lost
  # with probability loss; commands stay in order, the newest due wins, a lost one leaves
  # the last held. A command is mixed into the first step before whose end it arrived
  # (at 500 Hz a delay under 2 ms costs nothing). All 0: a perfect link.
  link: {latency_s: 0.0, jitter_s: 0.0, loss: 0.0, seed: 0}
  # A step without a new command: hold (the last one, as a zero-order hold) or advance_nrev
  # (the vibration controller's N/rev part advanced in phase; rsra_sim.link.HeldPredictor).
  missed_command: hold
  # advance_nrev: missed steps the vibration controller's command is advanced for before it
  # goes stale and fades (0: stale_after_steps). Real time runs with 25 (50 ms): a stall of
  # a few tens of ms rides through on the advanced command (docs/notes/stalls.md).
  advance_nrev_max_steps: 0
  # The two-tick pipeline: the command answering step k is applied from step k + this (at
  # tick k + 2 of the real-time loop for 1), so a command up to that many periods late is
  # still on time; a fixed delay the controller compensates (controller.loop_delay_steps + it).
  pipeline_steps: 0

divergence_guard:            # |state| bounds; crossing one stops the run (Diverged)
  u: 200.0                   # ft/s
  v: 200.0
  w: 200.0
  p: 3.0                     # rad/s
  q: 3.0
  r: 3.0
  phi: 1.0                   # rad
  theta: 1.0
  beta: 0.5                  # every MBC flap coordinate [rad]

sas:
  enabled: true
  roll_rate_lowpass_hz: 2.0  # the paper's 2-Hz low-pass on the roll-rate feedback
  # u_B1s = k_q q + k_theta theta; u_A1s = k_p p_f + k_phi phi; u_TR = k_r r; u_C = k_w w
  # [rad per rad/s, rad per rad, rad per ft/s]. Chosen by minimising the largest real part of
  # plant+SAS and plant+SAS+vibration controller (rotor_and_filter); see PHYSICS.md.
  gains: {k_p: 0.01, k_phi: -0.07, k_q: 0.15, k_theta: 0.15, k_r: 0.25, k_w: 0.0}

excitation:                  # prescribed swashplate excitation for system identification (rsra identify)
  # Orthogonal multisine (rsra_sim.excitation): lines at j / period_s in two bands, dealt to the
  # four controls in turn, Schroeder phases, raised-cosine ramp-in. Lines within
  # harmonic_guard_hz of a rotor harmonic k Omega are dropped (the airloads force those). Added
  # to the mixer as source 'excitation'; may use at most half of each authority and rate limit.
  enabled: false
  start_s: 0.5               # [s]
  ramp_s: 0.5                # raised-cosine ramp-in [s]
  period_s: 8.0              # multisine period [s] (line spacing 1/period_s Hz)
  low_band_hz: [0.2, 3.0]    # fuselage band [Hz]
  low_rms_rad:   {B1s: 0.002, theta_C: 0.002, A1s: 0.002, theta_TR: 0.002}
  rotor_band_per_rev: [0.5, 6.0]   # rotor band [x Omega], above the low band (N/rev inside)
  rotor_rms_rad: {B1s: 0.002, theta_C: 0.002, A1s: 0.002, theta_TR: 0.002}
  harmonic_guard_hz: 0.3     # [Hz]
