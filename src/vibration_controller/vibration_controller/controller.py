"""Supervised vibration controller: switching, fade, limits, input watchdog (pure numpy).

:class:`VibrationController` wraps the :class:`~.control_law.ControlLaw` with
what a HIL rig needs around a control law (switching, fade, watchdog, limits and the azimuth
check are the :class:`~.supervisor.Supervisor` the HHC shares; the settings are parsed in
:mod:`.settings`):

* **Switching.** The output is on when ``enabled`` and ``t >= switch_on_time_s``.
  Every change of the target (on, off, stale) is a linear fade of the output
  over ``fade_time_s``, so switching injects no step.
* **Filter-state policy** on enable (``filter_policy``): ``reset`` (default)
  zeroes the filters when the output is switched on or resumes after stale
  inputs; while off, the filters are held at zero. The paper's controller
  "locks onto the vibration phase and increases in amplitude" after switch-on,
  which is the reset behaviour. ``warm`` runs the filters all the time; note
  that an undamped filter driven at its own frequency grows linearly while the
  loop is open, so ``warm`` switches on with large filter states.
* **Limits.** Per-channel rate limit [rad/s] then authority limit [rad], both
  flagged when active. Channels not listed in ``outputs`` are held at zero
  (the paper did not implement the tail-rotor channel).
* **Watchdog.** Inputs are judged by their stamps, not by arrival: an input
  older than ``stale_after_periods`` control periods trips the watchdog, the
  output fades to zero and ``stale`` is flagged; it resumes (filters reset,
  fade in) when fresh inputs return. A non-finite input is never used: the
  step holds the last computed output, counts the event, and the input's age
  keeps growing until it is fresh and finite again.
* **Azimuth** (``filter_domain: azimuth``). The filters advance by the measured azimuth
  increment (wrapped to (-pi, pi]). A missing (non-finite) azimuth, a backward or zero step,
  or a step outside 0.5..1.5 x the design increment ``Omega T`` is an azimuth fault: the
  filters hold, the output fades out, and the event is counted (``azimuth_backward_events``,
  ``azimuth_missing_events``, ``azimuth_jump_events``); no division by the increment ever
  happens. The output resumes (filters reset under ``reset``) on the next good increment.
* **Estimator** (mode ``estimated_rotor``): the rotor MBC states come from
  :class:`~.estimator.RotorEstimator` (accelerations + rate gyros + the applied input); the
  blade-sensor values are never read. The estimator runs on every finite step, on or off.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Mapping

import numpy as np

from rsra_common.config import ConfigError
from rsra_common.interfaces import ACCEL_FIELDS
from rsra_common.model import RotorcraftModel

from .control_law import MODES, ControlLaw
from .estimator import GYRO_STATES, EstimatorError, EstimatorNoise, RotorEstimator
from .gains import Gains
from .kernels import all_finite, warm_up
# The settings live in .settings and the supervision in .supervisor; re-exported here, where
# the callers have always found them.
from .settings import (DEFAULT_ACCEL_DENSITY, DEFAULT_GYRO_DENSITY,  # noqa: F401
                       FILTER_POLICIES, ControllerSettings, parse_estimator,
                       load_controller_settings, parse_controller_settings,
                       parse_output_limits, settings_to_dict)
from .supervisor import (AzimuthCheck, StepResult, SupervisedCounters, Supervisor,  # noqa: F401
                         faded)

__all__ = ["ControllerSettings", "StepResult", "VibrationController", "parse_controller_settings",
           "load_controller_settings", "settings_to_dict", "build_controller"]

def estimator_noise(est: dict, period_s: float, sensors: Mapping | None = None) -> EstimatorNoise:
    """Noise of the estimator from the sensor model's settings (``est`` from the settings).

    The sensor file's ``sensors`` section is read if it exists: the accelerometer model
    (``sensors.accelerometer.noise_density.<ch>`` [unit/sqrt(Hz)] -> variance
    ``density^2 * rate / 2``; ``sensors.accelerometer.sampling``) when present, else the
    per-sample ``sensors.accel_noise_std.<ch>``; gyros from ``sensors.fuselage_noise_std.{p,q,r}``.
    A channel the file leaves at zero or does not give takes ``estimator.*_noise_density``.
    ``sensors``, if given, is used instead of the file's section (a scenario's merged one).
    """
    from rsra_common.config import load_yaml
    from rsra_common.paths import config_dir
    rate = 1.0 / period_s
    path = est["sensor_file"] or str(config_dir() / "simulator.yaml")
    if sensors is not None:
        path = "scenario"
    else:
        try:
            sensors = (load_yaml(path) or {}).get("sensors") or {}
        except (OSError, ConfigError):
            sensors = {}
    acc_model = sensors.get("accelerometer") if isinstance(sensors.get("accelerometer"), Mapping) else None
    src = {}
    acc = []
    for ch in ACCEL_FIELDS:
        v = 0.0
        if acc_model is not None:
            nd = (acc_model.get("noise_density") or {}).get(ch, 0.0)
            v, src[ch] = float(nd) ** 2 * rate / 2.0, f"{path}: sensors.accelerometer.noise_density.{ch}"
        else:
            std = (sensors.get("accel_noise_std") or {}).get(ch, 0.0)
            v, src[ch] = float(std) ** 2, f"{path}: sensors.accel_noise_std.{ch}"
        if not v > 0:
            v = est["accel_noise_density"][ch] ** 2 * rate / 2.0
            src[ch] = f"estimator.accel_noise_density.{ch}"
        acc.append(v)
    gyro = []
    for ch in GYRO_STATES:
        std = float((sensors.get("fuselage_noise_std") or {}).get(ch, 0.0))
        v, src[ch] = std ** 2, f"{path}: sensors.fuselage_noise_std.{ch}"
        if not v > 0:
            v = est["gyro_noise_density"][ch] ** 2 * rate / 2.0
            src[ch] = f"estimator.gyro_noise_density.{ch}"
        gyro.append(v)
    meas = est["measurement"]
    if meas == "auto":
        sampling = acc_model.get("sampling", "mean_over_step") if acc_model is not None else None
        if sampling is None:
            meas = "instantaneous"     # the sensor model without an accelerometer section
        elif sampling == "mean_over_step":
            meas = "mean_over_step"
        else:
            raise EstimatorError("estimator.measurement",
                                 f"the sensor file's sensors.accelerometer.sampling is {sampling!r}, "
                                 "which the estimator does not model; set estimator.measurement")
        if acc_model is not None and int(acc_model.get("delay_steps", 0) or 0) != 0:
            raise EstimatorError("estimator.measurement",
                                 "sensors.accelerometer.delay_steps > 0 is not modelled by the estimator")
    loc: tuple[float, ...] = (0.0, 0.0, 0.0)
    if acc_model is not None and isinstance(acc_model.get("location_ft"), Mapping):
        lf = acc_model["location_ft"]
        loc = tuple(float(lf.get(c, 0.0)) for c in ("x", "y", "z"))
    return EstimatorNoise(tuple(acc), tuple(gyro), est["rotor_process_density"],
                          est["fuselage_process_density"], meas, {"channels": src},
                          lever_arm_ft=loc)


class VibrationController(SupervisedCounters):
    """The control law under supervision; one :meth:`step` per control period.

    Parameters
    ----------
    gains : Gains
        Checked against ``model`` and ``period_s`` here.
    model : RotorcraftModel
    settings : ControllerSettings
    period_s : float
        Control period T [s] (the simulator step in lockstep).
    sensors : Mapping, optional
        The simulator's ``sensors`` section, for the estimator's noise (default: read
        from the sensor file named by the settings, or ``config/simulator.yaml``).

    Raises
    ------
    GainsError
        If the gains do not match the model or the rate (:meth:`Gains.check_against`).
    EstimatorError
        In mode ``estimated_rotor``, if the estimator cannot be designed (its noise
        settings or the design itself, :class:`~.estimator.RotorEstimator`).
    ValueError
        If ``settings.filter_domain`` or ``settings.mode`` is unknown (settings built
        by :func:`parse_controller_settings` never are).
    """

    def __init__(self, gains: Gains, model: RotorcraftModel, settings: ControllerSettings,
                 period_s: float, sensors: Mapping | None = None):
        gains.check_against(model, sample_rate_hz=1.0 / period_s)
        warm_up()   # the kernels compiled or loaded now, not in the first control period
        self.gains = gains
        self.model = model
        self.period_s = float(period_s)
        self.settings = settings
        self._sensors = sensors     # the simulator's sensors section for the estimator's noise
        self.law = ControlLaw(gains, period_s, settings.mode, model.rotor_state_indices,
                              model.fuselage_state_indices, filter_domain=settings.filter_domain,
                              loop_delay_steps=settings.loop_delay_steps)
        self._azimuth_domain = settings.filter_domain == "azimuth"
        self._azimuth = AzimuthCheck(gains.omega_rad_s * self.period_s)
        self._az_fault = False
        self.estimator: RotorEstimator | None = None
        self._est_rotor = np.zeros(len(model.rotor_state_indices))
        self._gyro = np.zeros(3)
        self._gyro_idx = np.array([list(model.fuselage_state_indices).index(model.state_index(s))
                                   for s in GYRO_STATES])
        if settings.mode == "estimated_rotor":
            self._build_estimator()
        self._servo = None
        if gains.servo is not None:
            # The design included servos: run their model on this controller's own command
            # (exact ZOH), feeding back its states. The SAS's share of the servo motion is
            # not known here and is left out (it is slow compared with N/rev).
            import scipy.linalg
            m = len(gains.control_names)
            wn = np.array([w for w, _ in gains.servo])
            ze = np.array([z for _, z in gains.servo])
            As = np.zeros((2 * m, 2 * m))
            As[:m, m:] = np.eye(m)
            As[m:, :m] = -np.diag(wn ** 2)
            As[m:, m:] = -np.diag(2 * ze * wn)
            Bs = np.zeros((2 * m, m))
            Bs[m:] = np.diag(wn ** 2)
            Mx = np.zeros((3 * m, 3 * m))
            Mx[:2 * m, :2 * m] = As * self.period_s
            Mx[:2 * m, 2 * m:] = Bs * self.period_s
            E = scipy.linalg.expm(Mx)
            self._servo = np.ascontiguousarray(E[:2 * m, :])
            self._servo_z = np.zeros(3 * m)   # [s; s_dot; u]
        self.supervisor = Supervisor(gains.control_names, settings, self.period_s,
                                     inputs=("accel", "rotor", "fuselage"))
        self._u = self.supervisor.u
        self.filter_names = tuple(gains.state_names[gains.n_model_states:])
        self._result = StepResult(self._u, 0.0, False, False, False, False, False, False, 0.0,
                                  self.law.filters.z)

    def _build_estimator(self) -> None:
        """Design the estimator now (refused with EstimatorError naming the cause)."""
        if self.estimator is None:
            noise = estimator_noise(self.settings.estimator or parse_estimator({}, "estimator"),
                                    self.period_s, self._sensors)
            self.estimator = RotorEstimator(self.model, self.period_s, noise)
            self._est_rotor_idx = np.asarray(self.model.rotor_state_indices)

    # -- supervision counters (the status message reports them) ---------------------------
    @property
    def _out_mask(self) -> np.ndarray:
        # (closed_loop.py reads it under this name)
        return self.supervisor.out_mask

    # -- run-time changes (the node maps parameters onto these) -------------------------
    def set_mode(self, mode: str) -> None:
        """Switch the feedback mode at run time (building the estimator on first use).

        Parameters
        ----------
        mode : str
            One of :data:`~.control_law.MODES`.

        Raises
        ------
        ValueError
            If ``mode`` is unknown (nothing is changed).
        EstimatorError
            If ``mode`` is ``estimated_rotor`` and the estimator cannot be designed.
        """
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "estimated_rotor":
            self._build_estimator()
        self.law.set_mode(mode)
        self.settings = replace(self.settings, mode=mode)

    def update_settings(self, settings: ControllerSettings) -> None:
        """Apply validated settings that may change at run time (not gains or period).

        Parameters
        ----------
        settings : ControllerSettings
            From :func:`parse_controller_settings`; the filter domain and loop delay are
            fixed at construction and not re-read.

        Raises
        ------
        ValueError, EstimatorError
            As :meth:`set_mode`, when the mode changes.
        """
        if settings.mode != self.settings.mode:
            self.set_mode(settings.mode)
        self.settings = settings
        self.supervisor.configure(settings)

    @property
    def needs_fuselage(self) -> bool:
        """Whether the fuselage state is an input (full-state feedback, the estimator's gyros)."""
        return self.law.needs_fuselage or self.settings.mode == "estimated_rotor"

    # -- the step -----------------------------------------------------------------------
    def step(self, t: float, accel: np.ndarray, accel_stamp: float, rotor: np.ndarray,
             rotor_stamp: float, fuselage: np.ndarray | None = None,
             fuselage_stamp: float = -math.inf, azimuth: float = math.nan,
             u_applied: np.ndarray | None = None) -> StepResult:
        """One control period at sim time ``t`` [s].

        Parameters
        ----------
        t : float
            Sim time of this step [s].
        accel : ndarray, shape (6,)
            Latest accelerations in :data:`~rsra_common.interfaces.ACCEL_FIELDS` order
            [ft/s^2, rad/s^2].
        accel_stamp : float
            Their stamp [s]; the watchdog judges the input's age by it.
        rotor : ndarray, shape (6,)
            Latest rotor states (beta_0, beta_1c, beta_1s [rad] and their rates [rad/s]);
            not read in mode ``estimated_rotor``.
        rotor_stamp : float
            Their stamp [s].
        fuselage : ndarray, shape (8,), optional
            Fuselage states in model order, needed by ``full_state`` and ``estimated_rotor``
            (its p, q, r are the rate gyros).
        fuselage_stamp : float
            Its stamp [s] (judged only when the fuselage is needed).
        azimuth : float
            Blade-1 azimuth of this step [rad] (RotorState.azimuth); used by
            ``filter_domain: azimuth``.
        u_applied : ndarray, shape (m,), optional
            Swashplate input applied over the previous step [rad] (estimator input).

        Returns
        -------
        StepResult
            The command ``u`` [rad] and the step's flags; the same object (and array) is
            reused on the next call.

        Notes
        -----
        Nothing is refused by exception: a non-finite or missing input, a stale stamp or an
        azimuth fault holds the filters and fades the output, and is flagged in the result.
        """
        t0 = time.perf_counter()
        s = self.settings
        sup = self.supervisor
        needs_fus = self.needs_fuselage
        est = self.estimator if s.mode == "estimated_rotor" else None
        finite = bool(all_finite(accel)
                      and (est is not None or all_finite(rotor))
                      and (not needs_fus or (fuselage is not None and all_finite(fuselage)))
                      and (est is None or (u_applied is not None and all_finite(u_applied))))
        nonfinite = not finite
        stamps = {"accel": accel_stamp, "rotor": rotor_stamp}
        if needs_fus:
            stamps["fuselage"] = fuselage_stamp
        stale = sup.watch(t, finite, stamps)

        dpsi = None
        if self._azimuth_domain:
            dpsi = self._azimuth.step(float(azimuth))
            self._az_fault = dpsi is None
        if est is not None and finite and fuselage is not None and u_applied is not None:
            # (finite implies both for the estimator's mode: it needs the fuselage)
            fuselage.take(self._gyro_idx, out=self._gyro)
            xh = est.step(accel, self._gyro, u_applied)
            xh.take(self._est_rotor_idx, out=self._est_rotor)
            rotor = self._est_rotor

        switched_on = sup.switched_on(t)
        active = switched_on and not stale and not self._az_fault
        if sup.rising(active) and s.filter_policy == "reset":
            self.law.reset()
        fresh = finite and not stale and not self._az_fault
        if self._servo is not None:
            self.law.x_servo[:] = self._servo_z[:self.law.x_servo.size]
        if fresh and (active or s.filter_policy == "warm"):
            u = self.law.step(accel, rotor, fuselage if self.law.needs_fuselage else None, dpsi)
            sup.u_raw[:] = u
        rate_limited, saturated = sup.finish(active)
        if self._servo is not None:
            sz = self._servo_z
            nm = self._u.size
            sz[2 * nm:] = self._u
            sz[:2 * nm] = self._servo @ sz

        r = self._result
        r.fade = sup.fade
        r.switched_on = switched_on
        r.active = active
        r.saturated = saturated
        r.rate_limited = rate_limited
        r.stale = stale
        r.nonfinite_input = nonfinite
        r.azimuth_fault = self._az_fault
        r.compute_time_us = (time.perf_counter() - t0) * 1e6
        return r


def build_controller(model_file: str, settings: ControllerSettings, period_s: float,
                     sensors: Mapping | None = None):
    """The controller for ``settings`` and its model: gains from its file or designed now.

    The controller node, the in-process runner and replay-check all build it here.

    Parameters
    ----------
    model_file : str
        Model YAML file.
    settings : ControllerSettings
        ``gains_file`` (if set) is loaded; else ``design`` overrides (if any) are merged
        into the model's design, else the model file's design is used at
        ``1 / period_s``.
    period_s : float
        Control period [s].
    sensors : Mapping, optional
        The simulator's ``sensors`` section, for the estimator.

    Returns
    -------
    controller : VibrationController
    model : RotorcraftModel

    Raises
    ------
    ConfigError
        If the model file is invalid, or (converted from EstimatorError) the estimator
        cannot be designed.
    GainsError
        If the gains file is malformed or does not match the model and rate.
    DesignError
        If the design (with the settings' overrides) is ill-posed.
    """
    from rsra_common.model import load_model
    from .design import design_from_file
    model, spec = load_model(model_file)
    if settings.gains_file:
        gains = Gains.load(settings.gains_file)
    elif settings.design:
        from .design import design_with_overrides
        gains = Gains.from_design(design_with_overrides(model, spec, settings.design))
    else:
        gains = Gains.from_design(design_from_file(model_file), sample_rate_hz=1.0 / period_s)
    try:
        return VibrationController(gains, model, settings, period_s, sensors), model
    except EstimatorError as exc:
        raise ConfigError(exc.field, exc.reason) from None
