"""The loop mathematics: is the loop a run flies stable, and with what margin (pure: no rclpy).

- :mod:`.closed_loop`: the discrete closed loop at the step rate (plant + sensors + SAS +
  controller + command path), built from the cores' own step maps; ``rsra run``'s check.
- :mod:`.loop_roots`: that loop's roots on a given plant model.
- :mod:`.perturb`: the plant perturbations (Omega, lag damper, Lock number, air density,
  Ixx, Iyy, gross weight, hub height, the accelerometer and command delays) as a small API:
  a name, a unit, simulator overrides, search limits; :func:`~.perturb.corners` for robust
  constraints.
- :mod:`.loop_model`: the blade-element plant's discrete linearisation, cached.
- :mod:`.margins`: least damping and its mode, multi-loop and loop-at-a-time disk margins at
  the plant input.
- :mod:`.search`: the smallest destabilising perturbation (ladder + bisection).
- :mod:`.hhc`: the HHC update's convergence radius on T identified on perturbed plants.
- :mod:`.airspeed`: every design on every airspeed's plant; one set of gains or a schedule.
- :mod:`.assess`: what ``rsra margins`` reports; :mod:`.plots`: disk margin against
  frequency, the tornado chart.
"""
