"""Settings of the FS-LQR vibration controller (``config/controller.yaml``): the dataclass,
its validation from a mapping or a YAML file, and its plain-data form (pure Python, no rclpy).

:func:`parse_output_limits` is shared by every controller (FS-LQR, HHC).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from rsra_common.config import (ConfigError, check_keys, get_bool, get_choice, get_int,
                                get_name_list, get_number, get_number_list)
from rsra_common.interfaces import ACCEL_FIELDS

from .control_law import FILTER_DOMAINS, MODES
from .estimator import GYRO_STATES, MEASUREMENTS

__all__ = ["ControllerSettings", "FILTER_POLICIES", "DEFAULT_ACCEL_DENSITY",
           "DEFAULT_GYRO_DENSITY", "parse_output_limits", "parse_controller_settings",
           "load_controller_settings", "settings_to_dict", "parse_estimator"]

FILTER_POLICIES = ("reset", "warm")


@dataclass(frozen=True)
class ControllerSettings:
    """Validated controller settings (``config/controller.yaml``, section ``controller``).

    Built by :func:`parse_controller_settings`; the defaults here are the fallbacks of
    that parser, not the shipped configuration.

    Attributes
    ----------
    mode : str
        Feedback mode, one of :data:`~.control_law.MODES`.
    enabled : bool
        Output switched on at all.
    switch_on_time_s : float
        Sim time the output switches on [s]; 0 = on from the start.
    fade_time_s : float
        Duration of every linear fade of the output [s].
    filter_policy : {"reset", "warm"}
        Filters zeroed on switch-on and resume, or run all the time.
    outputs : tuple of str
        Controls driven; the others are held at zero.
    authority_rad : tuple of float
        ``|u|`` limit per control [rad].
    rate_limit_rad_s : tuple of float
        ``|du/dt|`` limit per control [rad/s].
    stale_after_periods : int
        Input age [control periods] that trips the watchdog.
    gains_file : str
        Gains file; empty: design at start-up from the model file.
    loop_delay_steps : float
        N/rev delay compensated [control periods] (:func:`~.control_law.phase_compensate`).
    filter_domain : {"time", "azimuth"}
        Independent variable of the N/rev filters.
    estimator : dict or None
        The validated ``estimator`` mapping (every key present), None = defaults.
    design : dict or None
        Overrides merged into the model file's ``design`` section.
    """

    mode: str = "rotor_and_filter"
    enabled: bool = True
    switch_on_time_s: float = 1.0        # [s] sim time; 0 = on from the start
    fade_time_s: float = 0.02            # [s]
    filter_policy: str = "reset"
    outputs: tuple[str, ...] = ("B1s", "theta_C", "A1s")
    authority_rad: tuple[float, ...] = (0.035, 0.035, 0.035, 0.035)   # |u| limit [rad]
    rate_limit_rad_s: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0)        # |du/dt| limit [rad/s]
    stale_after_periods: int = 5
    gains_file: str = ""                 # empty: design at start-up from the model file
    loop_delay_steps: float = 1.0        # N/rev delay compensated [periods]; see phase_compensate
    filter_domain: str = "time"          # time | azimuth; the shipped default is config/controller.yaml's (azimuth)
    estimator: dict[str, Any] | None = None   # raw ``estimator`` mapping (validated), None = defaults
    design: dict[str, Any] | None = None      # overrides merged into the model file's design section


_KEYS = {"mode", "enabled", "switch_on_time_s", "fade_time_s", "filter_policy", "outputs",
         "authority_rad", "rate_limit_rad_s", "stale_after_periods", "gains_file",
         "loop_delay_steps", "filter_domain", "estimator", "design"}

_EST_KEYS = {"sensor_file", "measurement", "rotor_process_density", "fuselage_process_density",
             "accel_noise_density", "gyro_noise_density"}
#: Fallback sensor noise densities when the sensor file gives none [unit/sqrt(Hz)]: the
#: realistic defaults (3 ug/sqrt(Hz) quartz-flexure accelerometers; angular
#: accelerations from pairs 10 ft (roll) and 40 ft (pitch, yaw) apart; rate gyros of
#: 0.001 rad/s per sample at 500 Hz).
DEFAULT_ACCEL_DENSITY = {"u_dot": 9.7e-5, "v_dot": 9.7e-5, "w_dot": 9.7e-5,
                         "p_dot": 1.4e-5, "q_dot": 3.4e-6, "r_dot": 3.4e-6}
DEFAULT_GYRO_DENSITY = {"p": 6.3e-5, "q": 6.3e-5, "r": 6.3e-5}


def parse_estimator(d: object, prefix: str) -> dict[str, Any]:
    """Validate the ``estimator`` mapping.

    Parameters
    ----------
    d : mapping or None
        The section as read (None or empty: every default).
    prefix : str
        The dotted name of the section, for the errors.

    Returns
    -------
    dict
        A plain dict with every key, defaults filled in.

    Raises
    ------
    ConfigError
        Naming the field: not a mapping, an unknown key, or a bad value.
    """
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


def parse_output_limits(d: Mapping, control_names, prefix: str, base) -> tuple:
    """``(outputs, authority_rad, rate_limit_rad_s)`` of a controller section, validated.

    Shared by every controller (FS-LQR, HHC).

    Parameters
    ----------
    d : Mapping
        The controller section.
    control_names : sequence of str
        The model's controls (m of them).
    prefix : str
        Dotted path of the section, for errors.
    base : object
        Supplies the defaults: its ``outputs``, ``authority_rad``, ``rate_limit_rad_s``.

    Returns
    -------
    outputs : tuple of str
    authority_rad : list of float, length m
        [rad]
    rate_limit_rad_s : list of float, length m
        [rad/s]

    Raises
    ------
    ConfigError
        If ``outputs`` is not a list of unique names or names an unknown control, or a
        limit list is not m finite numbers, each > 0.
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
    """Validate a mapping of controller settings.

    Parameters
    ----------
    d : Mapping
        The ``controller`` section.
    control_names : sequence of str
        The model's controls.
    prefix : str
        Dotted path of the section, for errors.
    base : ControllerSettings, optional
        Defaults for the keys ``d`` does not give (default ``ControllerSettings()``).

    Returns
    -------
    ControllerSettings

    Raises
    ------
    ConfigError
        Naming the field, for: an unknown key; bad outputs or limits
        (:func:`parse_output_limits`); ``gains_file`` not a string; ``mode``,
        ``filter_policy`` or ``filter_domain`` not one of its choices; ``enabled`` not a
        bool; ``switch_on_time_s`` < 0; ``fade_time_s`` outside [0, 10];
        ``stale_after_periods`` not an integer in [1, 100000]; ``loop_delay_steps``
        outside [0, 20]; ``design`` not a mapping; and in ``estimator``: an unknown key,
        ``sensor_file`` not a string, ``measurement`` not ``auto`` or one of
        :data:`~.estimator.MEASUREMENTS`, a process or noise density not > 0, or an
        unknown channel.
    """
    base = base or ControllerSettings()
    check_keys(d, _KEYS, prefix)
    outputs, authority, rate = parse_output_limits(d, control_names, prefix, base)
    gains_file = d.get("gains_file", base.gains_file)
    if not isinstance(gains_file, str):
        raise ConfigError(f"{prefix}.gains_file", f"expected a path string, got {gains_file!r}")
    estimator = parse_estimator(d.get("estimator", base.estimator), f"{prefix}.estimator")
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
    """Read the ``controller`` section of a YAML file, with ``overrides`` merged on top.

    Parameters
    ----------
    path : str or Path
        A YAML file whose only top-level key may be ``controller``.
    control_names : sequence of str
        The model's controls.
    overrides : Mapping, optional
        Deep-merged over the section before validation.

    Returns
    -------
    ControllerSettings

    Raises
    ------
    ConfigError
        If the file cannot be read or is not a YAML mapping, has a top-level key other
        than ``controller``, or a setting is invalid (:func:`parse_controller_settings`).
    """
    from rsra_common.config import deep_merge, load_yaml
    d = load_yaml(path)
    check_keys(d, {"controller"})
    section = d.get("controller") or {}
    if overrides:
        section = deep_merge(section, overrides)
    return parse_controller_settings(section, control_names)


def settings_to_dict(s: ControllerSettings) -> dict:
    """Plain-data form of the settings (the ``controller`` section of a run record).

    Parameters
    ----------
    s : ControllerSettings

    Returns
    -------
    dict
        Every field, tuples as lists.
    """
    return {"mode": s.mode, "enabled": s.enabled, "switch_on_time_s": s.switch_on_time_s,
            "fade_time_s": s.fade_time_s, "filter_policy": s.filter_policy,
            "outputs": list(s.outputs), "authority_rad": list(s.authority_rad),
            "rate_limit_rad_s": list(s.rate_limit_rad_s),
            "stale_after_periods": s.stale_after_periods, "gains_file": s.gains_file,
            "loop_delay_steps": s.loop_delay_steps,
            "filter_domain": s.filter_domain, "estimator": s.estimator, "design": s.design}
