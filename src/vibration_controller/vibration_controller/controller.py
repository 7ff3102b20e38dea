"""Supervised vibration controller: switching, fade, limits, input watchdog (pure numpy).

:class:`VibrationController` wraps the :class:`~.control_law.ControlLaw` with
what a HIL rig needs around a control law:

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
from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np

from rsra_common.config import (ConfigError, check_keys, get_bool, get_choice, get_int,
                                get_name_list, get_number, get_number_list)
from rsra_common.interfaces import ACCEL_FIELDS
from rsra_common.model import RotorcraftModel

from .control_law import FILTER_DOMAINS, MODES, ControlLaw
from .estimator import GYRO_STATES, MEASUREMENTS, EstimatorError, EstimatorNoise, RotorEstimator
from .gains import Gains
from .kernels import all_finite, limit_output, warm_up

__all__ = ["ControllerSettings", "StepResult", "VibrationController", "parse_controller_settings",
           "load_controller_settings", "settings_to_dict", "build_controller"]

FILTER_POLICIES = ("reset", "warm")


@dataclass(frozen=True)
class ControllerSettings:
    """Validated controller settings (``config/controller.yaml``, section ``controller``)."""

    mode: str = "rotor_and_filter"
    enabled: bool = True
    switch_on_time_s: float = 1.0        # [s] sim time; 0 = on from the start
    fade_time_s: float = 0.02            # [s]
    filter_policy: str = "reset"
    outputs: tuple = ("B1s", "theta_C", "A1s")
    authority_rad: tuple = (0.035, 0.035, 0.035, 0.035)   # |u| limit per channel [rad]
    rate_limit_rad_s: tuple = (2.0, 2.0, 2.0, 2.0)        # |du/dt| limit per channel [rad/s]
    stale_after_periods: int = 5
    gains_file: str = ""                 # empty: design at start-up from the model file
    loop_delay_steps: float = 1.0        # N/rev delay compensated [periods]; see phase_compensate
    filter_domain: str = "time"          # time | azimuth (independent variable of the filters)
    estimator: dict | None = None        # raw ``estimator`` mapping (validated), None = defaults
    design: dict | None = None           # overrides merged into the model file's design section


_KEYS = {"mode", "enabled", "switch_on_time_s", "fade_time_s", "filter_policy", "outputs",
         "authority_rad", "rate_limit_rad_s", "stale_after_periods", "gains_file",
         "loop_delay_steps", "filter_domain", "estimator", "design"}

_EST_KEYS = {"sensor_file", "measurement", "rotor_process_density", "fuselage_process_density",
             "accel_noise_density", "gyro_noise_density"}
#: Fallback sensor noise densities when the sensor file gives none [unit/sqrt(Hz)]: the
#: issue-10 realistic defaults (3 ug/sqrt(Hz) quartz-flexure accelerometers; angular
#: accelerations from pairs 10 ft (roll) and 40 ft (pitch, yaw) apart; rate gyros of
#: 0.001 rad/s per sample at 500 Hz).
DEFAULT_ACCEL_DENSITY = {"u_dot": 9.7e-5, "v_dot": 9.7e-5, "w_dot": 9.7e-5,
                         "p_dot": 1.4e-5, "q_dot": 3.4e-6, "r_dot": 3.4e-6}
DEFAULT_GYRO_DENSITY = {"p": 6.3e-5, "q": 6.3e-5, "r": 6.3e-5}


def _parse_estimator(d, prefix: str) -> dict:
    """Validate the ``estimator`` mapping; returns a plain dict with every key."""
    d = d or {}
    if not isinstance(d, Mapping):
        raise ConfigError(prefix, "expected a mapping")
    check_keys(d, _EST_KEYS, prefix)
    sf = d.get("sensor_file", "")
    if not isinstance(sf, str):
        raise ConfigError(f"{prefix}.sensor_file", f"expected a path string, got {sf!r}")
    out = {"sensor_file": sf,
           "measurement": get_choice(d, "measurement", ("auto",) + MEASUREMENTS, prefix, "auto"),
           "rotor_process_density": get_number(d, "rotor_process_density", prefix, 1.0,
                                               minimum=0.0, exclusive_minimum=True),
           "fuselage_process_density": get_number(d, "fuselage_process_density", prefix, 0.1,
                                                  minimum=0.0, exclusive_minimum=True)}
    for key, names, dflt in (("accel_noise_density", ACCEL_FIELDS, DEFAULT_ACCEL_DENSITY),
                             ("gyro_noise_density", GYRO_STATES, DEFAULT_GYRO_DENSITY)):
        sub = d.get(key, dflt)
        if not isinstance(sub, Mapping):
            raise ConfigError(f"{prefix}.{key}", "expected a mapping of channel -> density")
        check_keys(sub, names, f"{prefix}.{key}")
        out[key] = {n: get_number(sub, n, f"{prefix}.{key}", dflt[n], minimum=0.0,
                                  exclusive_minimum=True) for n in names}
    return out


def faded(fade: float, target: float, period_s: float, fade_time_s: float) -> float:
    """One control period of the linear output fade toward ``target`` (0 or 1) over
    ``fade_time_s`` [s]; 0 switches at once. Shared by every controller's supervisor."""
    if fade_time_s <= 0.0:
        return target
    if fade < target:
        return min(target, fade + period_s / fade_time_s)
    if fade > target:
        return max(target, fade - period_s / fade_time_s)
    return fade


def parse_output_limits(d: Mapping, control_names, prefix: str, base) -> tuple:
    """``(outputs, authority_rad, rate_limit_rad_s)`` of a controller section, validated.

    Shared by every controller (FS-LQR, HHC): the outputs must be known controls and each
    limit, one per control, > 0. ``base`` supplies the defaults (its fields of those names).
    """
    m = len(control_names)
    outputs = tuple(get_name_list(d, "outputs", prefix, list(base.outputs)))
    for i, name in enumerate(outputs):
        if name not in control_names:
            raise ConfigError(f"{prefix}.outputs[{i}]",
                              f"unknown control {name!r} (controls: {', '.join(control_names)})")
    authority = get_number_list(d, "authority_rad", prefix, list(base.authority_rad), length=m)
    rate = get_number_list(d, "rate_limit_rad_s", prefix, list(base.rate_limit_rad_s), length=m)
    for key, values in (("authority_rad", authority), ("rate_limit_rad_s", rate)):
        for i, v in enumerate(values):
            if not v > 0:
                raise ConfigError(f"{prefix}.{key}[{i}]", f"must be > 0, got {v:g}")
    return outputs, authority, rate


def parse_controller_settings(d: Mapping, control_names, prefix: str = "controller",
                              base: ControllerSettings | None = None) -> ControllerSettings:
    """Validate a mapping of controller settings; unknown keys and bad values raise ConfigError."""
    base = base or ControllerSettings()
    check_keys(d, _KEYS, prefix)
    outputs, authority, rate = parse_output_limits(d, control_names, prefix, base)
    gains_file = d.get("gains_file", base.gains_file)
    if not isinstance(gains_file, str):
        raise ConfigError(f"{prefix}.gains_file", f"expected a path string, got {gains_file!r}")
    estimator = _parse_estimator(d.get("estimator", base.estimator), f"{prefix}.estimator")
    design = d.get("design", base.design) or {}
    if not isinstance(design, Mapping):
        raise ConfigError(f"{prefix}.design", "expected a mapping of design-section overrides")
    return ControllerSettings(
        mode=get_choice(d, "mode", tuple(MODES), prefix, base.mode),
        enabled=get_bool(d, "enabled", prefix, base.enabled),
        switch_on_time_s=get_number(d, "switch_on_time_s", prefix, base.switch_on_time_s,
                                    minimum=0.0),
        fade_time_s=get_number(d, "fade_time_s", prefix, base.fade_time_s, minimum=0.0,
                               maximum=10.0),
        filter_policy=get_choice(d, "filter_policy", FILTER_POLICIES, prefix, base.filter_policy),
        outputs=outputs,
        authority_rad=tuple(authority),
        rate_limit_rad_s=tuple(rate),
        stale_after_periods=get_int(d, "stale_after_periods", prefix, base.stale_after_periods,
                                    minimum=1, maximum=100000),
        gains_file=gains_file,
        loop_delay_steps=get_number(d, "loop_delay_steps", prefix, base.loop_delay_steps,
                                    minimum=0.0, maximum=20.0),
        filter_domain=get_choice(d, "filter_domain", FILTER_DOMAINS, prefix, base.filter_domain),
        estimator=estimator,
        design=dict(design),
    )


def load_controller_settings(path, control_names, overrides: Mapping | None = None
                             ) -> ControllerSettings:
    """Read the ``controller`` section of a YAML file, with ``overrides`` merged on top."""
    from rsra_common.config import deep_merge, load_yaml
    d = load_yaml(path)
    check_keys(d, {"controller"})
    section = d.get("controller") or {}
    if overrides:
        section = deep_merge(section, overrides)
    return parse_controller_settings(section, control_names)


def settings_to_dict(s: ControllerSettings) -> dict:
    """Plain-data form (the ``controller`` section of a run record)."""
    return {"mode": s.mode, "enabled": s.enabled, "switch_on_time_s": s.switch_on_time_s,
            "fade_time_s": s.fade_time_s, "filter_policy": s.filter_policy,
            "outputs": list(s.outputs), "authority_rad": list(s.authority_rad),
            "rate_limit_rad_s": list(s.rate_limit_rad_s),
            "stale_after_periods": s.stale_after_periods, "gains_file": s.gains_file,
            "loop_delay_steps": s.loop_delay_steps,
            "filter_domain": s.filter_domain, "estimator": s.estimator, "design": s.design}


def estimator_noise(est: dict, period_s: float, sensors: Mapping | None = None) -> EstimatorNoise:
    """Noise of the estimator from the sensor model's settings (``est`` from the settings).

    The sensor file's ``sensors`` section is read if it exists: the issue-10 accelerometer model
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


@dataclass
class StepResult:
    """One controller step. Arrays are reused between steps: copy to keep them."""

    u: np.ndarray              # commanded increments [rad], shape (m,)
    fade: float                # output fade factor 0..1
    switched_on: bool          # enabled and past the switch-on time
    active: bool               # output target is on (switched on and inputs fresh)
    saturated: bool
    rate_limited: bool
    stale: bool
    nonfinite_input: bool
    compute_time_us: float
    filter_states: np.ndarray  # shape (2 nf,)
    azimuth_fault: bool = False


class VibrationController:
    """The control law under supervision; one :meth:`step` per control period.

    Parameters
    ----------
    gains : Gains
        Checked against ``model`` and ``period_s`` here.
    model : RotorcraftModel
    settings : ControllerSettings
    period_s : float
        Control period T [s] (the simulator step in lockstep).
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
        self._dpsi_nominal = gains.omega_rad_s * self.period_s
        self._psi_prev = math.nan
        self.azimuth_backward_events = 0
        self.azimuth_missing_events = 0
        self.azimuth_jump_events = 0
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
        m = len(gains.control_names)
        self._out_mask = np.array([c in settings.outputs for c in gains.control_names], dtype=float)
        self._authority = np.array(settings.authority_rad, dtype=float)
        self._rate_step = np.array(settings.rate_limit_rad_s, dtype=float) * self.period_s
        self._u_raw = np.zeros(m)      # law output before fade, held over invalid steps
        self._u = np.zeros(m)          # last output after fade and limits
        self.fade = 0.0
        self._was_active = False
        self._last_valid_t = {"accel": -math.inf, "rotor": -math.inf, "fuselage": -math.inf}
        self.stale_events = 0
        self.nonfinite_events = 0
        self._stale = True  # no input yet; the first fresh one is not a "recovery"
        self.filter_names = tuple(gains.state_names[gains.n_model_states:])
        self._result = StepResult(self._u, 0.0, False, False, False, False, False, False, 0.0,
                                  self.law.filters.z)

    def _build_estimator(self) -> None:
        """Design the estimator now (refused with EstimatorError naming the cause)."""
        if self.estimator is None:
            noise = estimator_noise(self.settings.estimator or _parse_estimator({}, "estimator"),
                                    self.period_s, self._sensors)
            self.estimator = RotorEstimator(self.model, self.period_s, noise)
            self._est_rotor_idx = np.asarray(self.model.rotor_state_indices)

    # -- run-time changes (the node maps parameters onto these) -------------------------
    def set_enabled(self, enabled: bool) -> None:
        self.settings = replace(self.settings, enabled=bool(enabled))

    def set_mode(self, mode: str) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if mode == "estimated_rotor":
            self._build_estimator()
        self.law.set_mode(mode)
        self.settings = replace(self.settings, mode=mode)

    def update_settings(self, settings: ControllerSettings) -> None:
        """Apply validated settings that may change at run time (not gains or period)."""
        if settings.mode != self.settings.mode:
            self.set_mode(settings.mode)
        self.settings = settings
        self._out_mask[:] = [c in settings.outputs for c in self.gains.control_names]
        self._authority[:] = settings.authority_rad
        self._rate_step[:] = np.asarray(settings.rate_limit_rad_s) * self.period_s

    @property
    def needs_fuselage(self) -> bool:
        """The fuselage state is an input: full-state feedback or the estimator's rate gyros."""
        return self.law.needs_fuselage or self.settings.mode == "estimated_rotor"

    def _azimuth_step(self, azimuth: float) -> float | None:
        """The checked azimuth increment [rad], or None (fault or no previous sample)."""
        prev = self._psi_prev
        if not math.isfinite(azimuth):
            self.azimuth_missing_events += 1
            return None
        self._psi_prev = azimuth
        if not math.isfinite(prev):
            return None          # first sample: nothing to difference yet
        d = math.remainder(azimuth - prev, 2.0 * math.pi)   # wrapped to [-pi, pi]
        if d <= 0.0:
            self.azimuth_backward_events += 1
            return None
        if not 0.5 * self._dpsi_nominal <= d <= 1.5 * self._dpsi_nominal:
            self.azimuth_jump_events += 1
            return None
        return d

    # -- the step -----------------------------------------------------------------------
    def step(self, t: float, accel: np.ndarray, accel_stamp: float, rotor: np.ndarray,
             rotor_stamp: float, fuselage: np.ndarray | None = None,
             fuselage_stamp: float = -math.inf, azimuth: float = math.nan,
             u_applied: np.ndarray | None = None) -> StepResult:
        """One control period at sim time ``t`` [s].

        Parameters
        ----------
        accel : ndarray, shape (6,)
            Latest accelerations in :data:`~rsra_common.interfaces.ACCEL_FIELDS` order
            [ft/s^2, rad/s^2], stamped ``accel_stamp`` [s].
        rotor : ndarray, shape (6,)
            Latest rotor states (beta_0, beta_1c, beta_1s [rad] and their rates [rad/s]).
        fuselage : ndarray, shape (8,), optional
            Fuselage states in model order, needed by ``full_state`` and ``estimated_rotor``
            (its p, q, r are the rate gyros).
        azimuth : float
            Blade-1 azimuth of this step [rad] (RotorState.azimuth); used by
            ``filter_domain: azimuth``.
        u_applied : ndarray, shape (m,), optional
            Swashplate input applied over the previous step [rad] (estimator input).
        """
        t0 = time.perf_counter()
        s = self.settings
        limit = s.stale_after_periods * self.period_s + 1e-9 * self.period_s
        needs_fus = self.needs_fuselage
        est = self.estimator if s.mode == "estimated_rotor" else None
        finite = bool(all_finite(accel)
                      and (est is not None or all_finite(rotor))
                      and (not needs_fus or (fuselage is not None and all_finite(fuselage)))
                      and (est is None or (u_applied is not None and all_finite(u_applied))))
        nonfinite = not finite
        if finite:
            # Only finite inputs refresh the watchdog.
            self._last_valid_t["accel"] = accel_stamp
            self._last_valid_t["rotor"] = rotor_stamp
            if needs_fus:
                self._last_valid_t["fuselage"] = fuselage_stamp
        else:
            self.nonfinite_events += 1
        ages = [t - self._last_valid_t["accel"], t - self._last_valid_t["rotor"]]
        if needs_fus:
            ages.append(t - self._last_valid_t["fuselage"])
        stale = max(ages) > limit
        if stale and not self._stale:
            self.stale_events += 1
        self._stale = stale

        dpsi = None
        if self._azimuth_domain:
            dpsi = self._azimuth_step(float(azimuth))
            self._az_fault = dpsi is None
        if est is not None and finite and fuselage is not None and u_applied is not None:
            # (finite implies both for the estimator's mode: it needs the fuselage)
            fuselage.take(self._gyro_idx, out=self._gyro)
            xh = est.step(accel, self._gyro, u_applied)
            xh.take(self._est_rotor_idx, out=self._est_rotor)
            rotor = self._est_rotor

        switched_on = s.enabled and t >= s.switch_on_time_s - 1e-9 * self.period_s
        active = switched_on and not stale and not self._az_fault
        if active and not self._was_active and s.filter_policy == "reset":
            self.law.reset()
        fresh = finite and not stale and not self._az_fault
        if self._servo is not None:
            self.law.x_servo[:] = self._servo_z[:self.law.x_servo.size]
        if fresh and (active or s.filter_policy == "warm"):
            u = self.law.step(accel, rotor, fuselage if self.law.needs_fuselage else None, dpsi)
            self._u_raw[:] = u
        self._was_active = active

        # Fade toward the target, linearly over fade_time_s.
        self.fade = faded(self.fade, 1.0 if active else 0.0, self.period_s, s.fade_time_s)
        if self.fade == 0.0:
            self._u_raw[:] = 0.0  # faded out: nothing held over to the next switch-on

        # u_new = clip(u_prev + clip(fade * mask * u_raw - u_prev, +-rate T), +-authority)
        rate_limited, saturated = limit_output(self._u_raw, self._out_mask, self.fade,
                                               self._rate_step, self._authority, self._u)
        if self._servo is not None:
            sz = self._servo_z
            nm = self._u.size
            sz[2 * nm:] = self._u
            sz[:2 * nm] = self._servo @ sz

        r = self._result
        r.fade = self.fade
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
    """``(VibrationController, model)`` for ``settings``: gains from its file or designed now.

    The controller node, the in-process runner and replay-check all build it here.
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
