"""Validated simulator settings (``config/simulator.yaml``).

Every value is checked; a bad or unknown key raises :class:`rsra_common.config.ConfigError`
naming the dotted field (``actuation.authority_rad.A1s``). All keys are required in the file
(it is the single documented source of the defaults); ``overrides`` is merged on top.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from rsra_common.config import (ConfigError, check_keys, deep_merge, get_bool, get_choice,
                                get_int, get_name_list, get_number, get_str, load_yaml)
from rsra_common.interfaces import ACCEL_FIELDS, CONTROL_NAMES, FUSELAGE_FIELDS, MODEL_STATES

from .accelerometer import SAMPLING_MODES, AccelerometerSpec
from .actuation import ActuationSpec, ServoSpec
from .airloads import AirloadSpec, Harmonic
from .elastic_fuselage import ElasticFuselageSpec
from .elastic_fuselage import spec_from_dict as parse_elastic_fuselage
from .excitation import ExcitationSpec
from .link import MISSED_COMMAND_MODES, LinkSpec
from .sas import SasGains
from .sensors import SensorSpec

__all__ = ["SimulatorSettings", "load_simulator_settings", "settings_from_dict",
           "DEFAULT_SETTINGS_PATH", "CONTROL_NAMES"]

DEFAULT_SETTINGS_PATH = Path(__file__).resolve().parents[3] / "config" / "simulator.yaml"
#: guard_bounds keys: the fuselage states but psi, and "beta" for every flap coordinate
_GUARD = FUSELAGE_FIELDS[:8] + ("beta",)


@dataclass(frozen=True)
class SimulatorSettings:
    """All simulator settings (see config/simulator.yaml for meaning and units)."""

    step_rate_hz: float
    initial_state: str
    initial_offset: dict[str, float]
    azimuth0_rad: float
    omega_scale: float
    kinematic_terms: bool
    rotor_F_scale: float
    rotor_G_scale: float
    airloads: AirloadSpec
    sensors: SensorSpec
    actuation: ActuationSpec
    guard_bounds: dict[str, float]
    sas: SasGains
    excitation: ExcitationSpec = ExcitationSpec()
    #: (start_s, duration_s, final_scale) of a linear rotor-speed ramp, or None (rotor.omega_ramp)
    omega_ramp: tuple[float, float, float] | None = None
    #: False: RotorState carries NaN blade and MBC values (sensors.blade_sensors)
    blade_sensors: bool = True
    plant: str = "linear"
    blade_element_file: str = ""
    blade_element_overrides: dict[str, Any] | None = None
    #: the elastic fuselage and its station accelerometers (off: today's plant)
    elastic_fuselage: ElasticFuselageSpec = ElasticFuselageSpec()

    @property
    def dt(self) -> float:
        """The step [s]: ``1 / step_rate_hz``."""
        return 1.0 / self.step_rate_hz


def _channels(d, key, prefix, names, minimum=None, maximum=None):
    p = f"{prefix}.{key}" if prefix else key
    sub = d.get(key)
    if not isinstance(sub, Mapping):
        raise ConfigError(p, f"expected a mapping {{{', '.join(names)}}}")
    sub = check_keys(sub, names, p)
    return tuple(get_number(sub, n, p, minimum=minimum, maximum=maximum) for n in names)


def _harmonics(d, key, prefix):
    p = f"{prefix}.{key}"
    items = d.get(key)
    if not isinstance(items, list):
        raise ConfigError(p, "expected a list of {harmonic, cos, sin}")
    out = []
    for i, it in enumerate(items):
        pi = f"{p}[{i}]"
        it = check_keys(it, ("harmonic", "cos", "sin"), pi)
        out.append(Harmonic(get_int(it, "harmonic", pi, minimum=0, maximum=100),
                            get_number(it, "cos", pi), get_number(it, "sin", pi)))
    return tuple(out)


_FRAME_ID = re.compile(r"^[A-Za-z_][A-Za-z0-9_/]*$")
#: Largest accelerometer delay [steps] (a ring buffer of this many samples).
MAX_DELAY_STEPS = 1000


def _sensors(d: Mapping, rate: float) -> SensorSpec:
    se = d.get("sensors")
    se = check_keys(se, ("truth_points", "accelerometer", "fuselage_noise_std",
                         "blade_flap_noise_std_rad", "blade_flap_rate_noise_std_rad_s",
                         "blade_sensors", "azimuth_counts_per_rev"), "sensors")
    ac = se.get("accelerometer")
    p = "sensors.accelerometer"
    ac = check_keys(ac, ("sampling", "anti_alias", "noise_density", "bias", "quantisation",
                         "delay_steps", "location_ft", "frame_id"), p)
    aa = ac.get("anti_alias")
    aa = check_keys(aa, ("cutoff_hz", "damping"), p + ".anti_alias")
    nyquist = 0.5 * rate
    cutoff = get_number(aa, "cutoff_hz", p + ".anti_alias", minimum=0.0, exclusive_minimum=True)
    if not cutoff < nyquist:
        raise ConfigError(p + ".anti_alias.cutoff_hz",
                          f"must be below the Nyquist frequency {nyquist:g} Hz of the "
                          f"{rate:g}-Hz step rate, got {cutoff:g}")
    loc = ac.get("location_ft")
    if not isinstance(loc, Mapping):
        raise ConfigError(p + ".location_ft", "expected a mapping {x, y, z} [ft]")
    loc = check_keys(loc, ("x", "y", "z"), p + ".location_ft")
    frame_id = get_str(ac, "frame_id", p)
    if not _FRAME_ID.match(frame_id):
        raise ConfigError(p + ".frame_id", f"expected a ROS frame name, got {frame_id!r}")
    acc = AccelerometerSpec(
        sampling=get_choice(ac, "sampling", SAMPLING_MODES, p),
        anti_alias_cutoff_hz=cutoff,
        anti_alias_damping=get_number(aa, "damping", p + ".anti_alias", minimum=0.0,
                                      exclusive_minimum=True, maximum=5.0),
        noise_density=_channels(ac, "noise_density", p, ACCEL_FIELDS, minimum=0.0),
        bias=_channels(ac, "bias", p, ACCEL_FIELDS),
        quantisation=_channels(ac, "quantisation", p, ACCEL_FIELDS, minimum=0.0),
        delay_steps=get_int(ac, "delay_steps", p, minimum=0, maximum=MAX_DELAY_STEPS),
        location_ft=tuple(get_number(loc, c, p + ".location_ft", minimum=-200.0, maximum=200.0)
                          for c in ("x", "y", "z")),
        frame_id=frame_id)
    return SensorSpec(
        truth_points=get_int(se, "truth_points", "sensors", minimum=8, maximum=64),
        accelerometer=acc,
        fuselage_noise_std=_channels(se, "fuselage_noise_std", "sensors", FUSELAGE_FIELDS,
                                     minimum=0.0),
        blade_flap_noise_std_rad=get_number(se, "blade_flap_noise_std_rad", "sensors", minimum=0.0),
        blade_flap_rate_noise_std_rad_s=get_number(se, "blade_flap_rate_noise_std_rad_s", "sensors",
                                                   minimum=0.0),
        azimuth_counts_per_rev=get_int(se, "azimuth_counts_per_rev", "sensors", 0, minimum=0,
                                       maximum=1 << 24))


def settings_from_dict(d: Mapping, source: str | None = None) -> SimulatorSettings:
    """Validate a simulator settings mapping (every key required, as in simulator.yaml).

    Parameters
    ----------
    d : mapping
        The settings, as :func:`load_simulator_settings` reads them.
    source : str, optional
        The file they came from, named in the error.

    Returns
    -------
    SimulatorSettings

    Raises
    ------
    ConfigError
        Naming the dotted field of the first bad, missing or unknown value.
    """
    try:
        return _parse(d)
    except ConfigError as exc:
        if source and exc.source is None:
            raise ConfigError(exc.field, exc.reason, source) from None
        raise


def _parse(d: Mapping) -> SimulatorSettings:
    check_keys(d, ("step_rate_hz", "plant", "blade_element", "initial_state", "rotor", "airloads",
                   "sensors", "actuation", "divergence_guard", "sas", "excitation",
                   "elastic_fuselage"))
    rate = get_number(d, "step_rate_hz", minimum=50.0, maximum=20000.0)
    plant = get_choice(d, "plant", ("linear", "blade_element"), "")
    be_file, be_over = _blade_element(d.get("blade_element"), plant)
    mode, offset = _initial_state(d.get("initial_state"))
    ro = _rotor(d.get("rotor"))
    airloads = _airloads(d.get("airloads"), ro.azimuth0_rad)
    sensors = _sensors(d, rate)
    blade_sensors = get_bool(d["sensors"], "blade_sensors", "sensors", True)  # checked: _sensors
    actuation = _actuation(d.get("actuation"), rate)
    bounds = _guard_bounds(d.get("divergence_guard"))
    sas = _sas(d.get("sas"))
    excitation = _excitation(d.get("excitation"), rate)
    if excitation.enabled:   # the excitation is one more command source of the mixer
        from dataclasses import replace
        actuation = replace(actuation, sources=tuple(actuation.sources) + ("excitation",))
    return SimulatorSettings(step_rate_hz=rate, initial_state=mode, initial_offset=offset,
                             azimuth0_rad=ro.azimuth0_rad, omega_scale=ro.omega_scale,
                             kinematic_terms=ro.kinematic_terms, rotor_F_scale=ro.F_scale,
                             rotor_G_scale=ro.G_scale, airloads=airloads,
                             sensors=sensors, actuation=actuation, guard_bounds=bounds, sas=sas,
                             excitation=excitation, omega_ramp=ro.omega_ramp,
                             blade_sensors=blade_sensors, plant=plant,
                             blade_element_file=be_file, blade_element_overrides=dict(be_over),
                             elastic_fuselage=parse_elastic_fuselage(d.get("elastic_fuselage")))


def _blade_element(be: object, plant: str) -> tuple[str, Mapping[str, Any]]:
    """``blade_element``: the parameter file and the overrides merged into it (checked
    against the blade-element loader when ``plant`` is ``blade_element``)."""
    be = check_keys(be, ("file", "overrides"), "blade_element")
    be_file = str(be.get("file") or "")
    be_over = be.get("overrides") or {}
    if not isinstance(be_over, Mapping):
        raise ConfigError("blade_element.overrides", "expected a mapping merged into the file")
    if plant == "blade_element":
        _check_blade_element(be_file, be_over)
    return be_file, be_over


def _initial_state(ini: object) -> tuple[str, dict[str, float]]:
    """``initial_state``: the mode and the offset of each named model state."""
    ini = check_keys(ini, ("mode", "offset"), "initial_state")
    mode = get_choice(ini, "mode", ("rest", "forced_steady_state"), "initial_state")
    off_raw = ini.get("offset") or {}
    off_raw = check_keys(off_raw, MODEL_STATES, "initial_state.offset")
    return mode, {k: get_number(off_raw, k, "initial_state.offset") for k in off_raw}


class _Rotor(NamedTuple):
    azimuth0_rad: float
    omega_scale: float
    kinematic_terms: bool
    F_scale: float
    G_scale: float
    omega_ramp: tuple[float, float, float] | None


def _rotor(ro: object) -> _Rotor:
    """``rotor``: the azimuth origin, speed scale, coupling terms and optional speed ramp."""
    ro = check_keys(ro, ("azimuth0_rad", "omega_scale", "kinematic_terms", "F_scale", "G_scale",
                         "omega_ramp"), "rotor")
    az0 = get_number(ro, "azimuth0_rad", "rotor")
    om_s = get_number(ro, "omega_scale", "rotor", minimum=0.5, maximum=1.5)
    kin = get_bool(ro, "kinematic_terms", "rotor")
    fs = get_number(ro, "F_scale", "rotor", minimum=0.0, maximum=5.0)
    gs = get_number(ro, "G_scale", "rotor", minimum=0.0, maximum=5.0)
    ramp = None
    rr = ro.get("omega_ramp")   # optional: a linear rotor-speed ramp from omega_scale
    if rr is not None:
        rr = check_keys(rr, ("start_s", "duration_s", "final_scale"), "rotor.omega_ramp")
        ramp = (get_number(rr, "start_s", "rotor.omega_ramp", minimum=0.0),
                get_number(rr, "duration_s", "rotor.omega_ramp", minimum=0.0),
                get_number(rr, "final_scale", "rotor.omega_ramp", minimum=0.5, maximum=1.5))
    return _Rotor(az0, om_s, kin, fs, gs, ramp)


def _airloads(al: object, az0: float) -> AirloadSpec:
    """``airloads``: the flap and hub-shear harmonics, the flap damping and stiffness."""
    al = check_keys(al, ("flap_damping_1_s", "flap_stiffness_1_s2", "flap", "hub_shear"),
                    "airloads")
    return AirloadSpec(flap=_harmonics(al, "flap", "airloads"),
                       hub_shear=_harmonics(al, "hub_shear", "airloads"),
                       flap_damping=get_number(al, "flap_damping_1_s", "airloads", minimum=0.0),
                       flap_stiffness=get_number(al, "flap_stiffness_1_s2", "airloads",
                                                 minimum=0.0),
                       azimuth0_rad=az0)


def _servo(sv: object, rate: float) -> ServoSpec | None:
    """``actuation.servo`` (optional: second-order servos; None when absent or disabled);
    every natural frequency below the step's Nyquist frequency."""
    if sv is None:
        return None
    sp = "actuation.servo"
    sv = check_keys(sv, ("enabled", "natural_frequency_hz", "damping", "rate_limit_rad_s",
                         "hysteresis_rad", "deadband_rad"), sp)
    if not get_bool(sv, "enabled", sp):
        return None
    wn = _channels(sv, "natural_frequency_hz", sp, CONTROL_NAMES, minimum=0.0)
    for name, f in zip(CONTROL_NAMES, wn):
        if not 0.0 < f < 0.5 * rate:
            raise ConfigError(f"{sp}.natural_frequency_hz.{name}",
                              f"{f:g} Hz must be > 0 and below the Nyquist frequency "
                              f"{0.5 * rate:g} Hz of the {rate:g} Hz step")
    return ServoSpec(
        natural_frequency_hz=wn,
        damping=_channels(sv, "damping", sp, CONTROL_NAMES, minimum=0.0, maximum=10.0),
        rate_limit_rad_s=_channels(sv, "rate_limit_rad_s", sp, CONTROL_NAMES, minimum=0.0),
        hysteresis_rad=_channels(sv, "hysteresis_rad", sp, CONTROL_NAMES, minimum=0.0,
                                 maximum=0.1),
        deadband_rad=_channels(sv, "deadband_rad", sp, CONTROL_NAMES, minimum=0.0,
                               maximum=0.1))


def _actuation(ac: object, rate: float) -> ActuationSpec:
    """``actuation``: trim, authority, rate limits, lag, sources, staleness, servos, link."""
    ac = check_keys(ac, ("trim_rad", "authority_rad", "rate_limit_rad_s", "actuator_lag", "sources",
                         "stale_after_steps", "stale_decay_time_s", "servo", "link",
                         "missed_command", "pipeline_steps", "advance_nrev_max_steps"),
                    "actuation")
    servo = _servo(ac.get("servo"), rate)
    lag = ac.get("actuator_lag")
    lag = check_keys(lag, ("enabled", "time_constant_s"), "actuation.actuator_lag")
    return ActuationSpec(
        trim_rad=_channels(ac, "trim_rad", "actuation", CONTROL_NAMES, minimum=-0.5, maximum=0.5),
        authority_rad=_channels(ac, "authority_rad", "actuation", CONTROL_NAMES, minimum=0.0,
                                maximum=0.5),
        rate_limit_rad_s=_channels(ac, "rate_limit_rad_s", "actuation", CONTROL_NAMES, minimum=0.0),
        lag_enabled=get_bool(lag, "enabled", "actuation.actuator_lag"),
        lag_time_constant_s=get_number(lag, "time_constant_s", "actuation.actuator_lag",
                                       minimum=0.0, exclusive_minimum=True),
        sources=tuple(get_name_list(ac, "sources", "actuation")),
        stale_after_steps=get_int(ac, "stale_after_steps", "actuation", minimum=0),
        stale_decay_time_s=get_number(ac, "stale_decay_time_s", "actuation", minimum=0.0,
                                      exclusive_minimum=True),
        servo=servo, link=_link(ac.get("link")),
        missed_command=get_choice(ac, "missed_command", MISSED_COMMAND_MODES, "actuation",
                                  "hold"),
        pipeline_steps=get_int(ac, "pipeline_steps", "actuation", 0, minimum=0, maximum=10),
        advance_nrev_max_steps=get_int(ac, "advance_nrev_max_steps", "actuation", 0, minimum=0,
                                       maximum=1000))


def _guard_bounds(dg: object) -> dict[str, float]:
    """``divergence_guard``: the bound (> 0) on each guarded state."""
    dg = check_keys(dg, _GUARD, "divergence_guard")
    return {k: get_number(dg, k, "divergence_guard", minimum=0.0, exclusive_minimum=True)
            for k in _GUARD}


def _sas(sa: object) -> SasGains:
    """``sas``: on or off, the roll-rate low-pass and the six gains."""
    sa = check_keys(sa, ("enabled", "roll_rate_lowpass_hz", "gains"), "sas")
    gd = sa.get("gains")
    gnames = ("k_p", "k_phi", "k_q", "k_theta", "k_r", "k_w")
    gd = check_keys(gd, gnames, "sas.gains")
    gains = {g: get_number(gd, g, "sas.gains", minimum=-10.0, maximum=10.0) for g in gnames}
    return SasGains(enabled=get_bool(sa, "enabled", "sas"),
                    roll_rate_lowpass_hz=get_number(sa, "roll_rate_lowpass_hz", "sas", minimum=0.0,
                                                    exclusive_minimum=True),
                    **gains)


def _link(li) -> LinkSpec | None:
    """Validated ``actuation.link`` (optional; None or all zero = a perfect link)."""
    if li is None:
        return None
    p = "actuation.link"
    li = check_keys(li, ("latency_s", "jitter_s", "loss", "seed"), p)
    lat = get_number(li, "latency_s", p, 0.0, minimum=0.0, maximum=1.0)
    jit = get_number(li, "jitter_s", p, 0.0, minimum=0.0, maximum=1.0)
    loss = get_number(li, "loss", p, 0.0, minimum=0.0)
    if not loss < 1.0:
        raise ConfigError(p + ".loss", f"must be in [0, 1) (a probability; 1 loses every "
                          f"command), got {loss:g}")
    seed = get_int(li, "seed", p, 0, minimum=0, maximum=2 ** 63 - 1)
    return LinkSpec(latency_s=lat, jitter_s=jit, loss=loss, seed=seed)


def _excitation(ex, rate: float) -> ExcitationSpec:
    """Validated ``excitation`` section. Its fit to the actuation limits depends on the rotor
    speed and is checked when the simulator core is built
    (:func:`rsra_sim.excitation.check_excitation`)."""
    p = "excitation"
    if ex is None:
        raise ConfigError(p, "missing section (set enabled: false to switch it off)")
    ex = check_keys(ex, ("enabled", "start_s", "ramp_s", "period_s", "low_band_hz", "low_rms_rad",
                         "rotor_band_per_rev", "rotor_rms_rad", "harmonic_guard_hz"), p)

    def band(key, hi):
        v = ex.get(key)
        if not (isinstance(v, list) and len(v) == 2):
            raise ConfigError(f"{p}.{key}", "expected [low, high]")
        lo_v = get_number({"[0]": v[0]}, "[0]", f"{p}.{key}", minimum=0.0, maximum=hi)
        hi_v = get_number({"[1]": v[1]}, "[1]", f"{p}.{key}", minimum=0.0, maximum=hi)
        if not hi_v > lo_v:
            raise ConfigError(f"{p}.{key}", f"high ({hi_v:g}) must exceed low ({lo_v:g})")
        return (lo_v, hi_v)

    spec = ExcitationSpec(
        enabled=get_bool(ex, "enabled", p),
        start_s=get_number(ex, "start_s", p, minimum=0.0),
        ramp_s=get_number(ex, "ramp_s", p, minimum=0.0),
        period_s=get_number(ex, "period_s", p, minimum=0.5, maximum=600.0),
        low_band_hz=band("low_band_hz", rate / 2),
        low_rms_rad=_channels(ex, "low_rms_rad", p, CONTROL_NAMES, minimum=0.0, maximum=0.1),
        rotor_band_per_rev=band("rotor_band_per_rev", 20.0),
        rotor_rms_rad=_channels(ex, "rotor_rms_rad", p, CONTROL_NAMES, minimum=0.0, maximum=0.1),
        harmonic_guard_hz=get_number(ex, "harmonic_guard_hz", p, minimum=0.0))
    return spec


def _check_blade_element(path: str, overrides: Mapping) -> None:
    """Validate the blade-element parameters now, naming the key under ``blade_element``."""
    from .blade_element.params import load_blade_element_params
    try:
        load_blade_element_params(path or None, overrides=overrides)
    except ConfigError as exc:
        where = "overrides" if _has_key(overrides, exc.field) else "file"
        raise ConfigError(f"blade_element.{where}.{exc.field}", exc.reason) from None


def _has_key(d: Mapping, dotted: str) -> bool:
    for part in dotted.split("."):
        part = part.split("[")[0]
        if not isinstance(d, Mapping) or part not in d:
            return False
        d = d[part]
    return True


def load_simulator_settings(path: str | Path | None = None,
                            overrides: Mapping | None = None) -> SimulatorSettings:
    """Load and validate ``path`` (default config/simulator.yaml), ``overrides`` merged on top.

    Parameters
    ----------
    path : str or Path, optional
        The settings file (default :data:`DEFAULT_SETTINGS_PATH`).
    overrides : mapping, optional
        Merged into the file's mapping before it is validated.

    Returns
    -------
    SimulatorSettings

    Raises
    ------
    ConfigError
        Naming the dotted field of the first bad, missing or unknown value.
    """
    path = Path(path) if path is not None else DEFAULT_SETTINGS_PATH
    data = load_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    return settings_from_dict(data, source=str(path))
