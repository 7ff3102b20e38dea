"""HHC settings (``config/hhc.yaml``, section ``hhc``): the dataclass, its validation and its
plain-data form (pure Python)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from rsra_common.config import (ConfigError, check_keys, deep_merge, get_bool, get_choice,
                                get_int, get_name_list, get_number, load_yaml)
from rsra_common.interfaces import ACCEL_FIELDS

from ..settings import parse_output_limits

__all__ = ["HhcSettings", "parse_hhc_settings", "load_hhc_settings", "hhc_settings_to_dict",
           "CHECK_REFERENCES", "CHECK_SAMPLINGS", "ONLINE_RECHECKS"]

#: ``check.reference`` values other than a T-file path. ``oracle``: as ``model`` before the
#: run, and the online re-check also against that reference (a study of an oracle flight
#: computer, named wherever it is used); see ``check.online``.
CHECK_REFERENCES = ("model", "none", "oracle")
#: ``check.online``: what each online (RLS) estimate's gains are re-checked against.
#: ``last_accepted``: the T whose gains are flying (what the flight computer has);
#: ``oracle``: the check reference (a plant-derived T the flight computer cannot know).
ONLINE_RECHECKS = ("last_accepted", "oracle")
#: Accelerometer sampling the model reference T assumes (as ``sensors.accelerometer.sampling``).
CHECK_SAMPLINGS = ("mean_over_step", "instantaneous")


@dataclass(frozen=True)
class HhcSettings:
    """Validated HHC settings (``config/hhc.yaml``, section ``hhc``). Units: rad, rad/s, s."""

    enabled: bool = True
    switch_on_time_s: float = 1.0
    fade_time_s: float = 0.02
    outputs: tuple[str, ...] = ("B1s", "theta_C", "A1s")
    authority_rad: tuple[float, ...] = (0.035, 0.035, 0.035, 0.035)
    rate_limit_rad_s: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0)
    stale_after_periods: int = 5
    harmonic: int = 0                      # 0: the blade count N
    channels: tuple[str, ...] = ("w_dot", "p_dot", "q_dot")
    z_scale: tuple[float, ...] = (0.3, 0.026, 0.002)   # typical N/rev level per channel: W_z = 1/scale^2
    u_scale_rad: float = 0.0035            # W_u = control_weight / u_scale^2
    control_weight: float = 0.0
    rate_weight: float = 0.0               # Johnson's W_du = rate_weight / u_scale^2
    alpha: float = 0.5
    update_every_revs: int = 1             # M
    settle_revs: int = 1                   # revolutions skipped after an update
    t_file: str = ""                       # empty: `rsra run` identifies T before the run
    identification: str = "offline"        # offline | online
    forgetting: float = 0.95               # online RLS forgetting factor per update
    dither_rad: float = 0.0                # online: random +- dither on every harmonic [rad]
    dither_updates: int = 20               # online: dither on the first updates only (0: always)
    prior_u_rad: float = 0.001             # online: P0 = I / prior_u^2 on the T columns [1/rad^2]
    seed: int = 0                          # dither stream
    check_reference: str = "model"         # model | none | path of an independent T file
    check_sampling: str = "mean_over_step"  # the accelerometer the model reference assumes
    check_on_fail: str = "refuse"          # refuse | warn (rho >= 1 against the reference)
    check_uncertainty_se: float = 2.0      # perturb T by this many stated standard errors
    check_draws: int = 200                 # seeded perturbations of T
    check_online: str = "last_accepted"    # last_accepted | oracle (see ONLINE_RECHECKS)

    @property
    def mode(self) -> str:
        """The controller's mode name, ``"hhc"`` (as the FS-LQR settings' ``mode``)."""
        return "hhc"


_KEYS = {"enabled", "switch_on_time_s", "fade_time_s", "outputs", "authority_rad",
         "rate_limit_rad_s", "stale_after_periods", "harmonic", "channels", "z_scale",
         "u_scale_rad", "control_weight", "rate_weight", "alpha", "update_every_revs",
         "settle_revs", "t_file", "identification", "online", "check"}
_ONLINE_KEYS = {"forgetting", "dither_rad", "dither_updates", "prior_u_rad", "seed"}
_CHECK_KEYS = {"reference", "sampling", "on_fail", "uncertainty_se", "draws", "online"}


def parse_hhc_settings(d: Mapping, control_names, prefix: str = "hhc",
                       base: HhcSettings | None = None) -> HhcSettings:
    """Validate a mapping of HHC settings (the ``hhc`` section of ``config/hhc.yaml``).

    Parameters
    ----------
    d : Mapping
        The section's keys (``_KEYS``; ``online`` and ``check`` sub-mappings).
    control_names : sequence of str
        The plant's control names, which ``outputs`` must be drawn from.
    prefix : str
        Dotted name of the section, for the error messages.
    base : HhcSettings, optional
        The values of keys ``d`` leaves out (default: :class:`HhcSettings`'s defaults).

    Returns
    -------
    HhcSettings
        ``check.reference: oracle`` is stored as reference ``model`` with ``check_online``
        ``oracle``.

    Raises
    ------
    ConfigError
        Naming the dotted key: an unknown key; an output not among ``control_names`` or bad
        limits; a channel not an acceleration name; ``z_scale`` not a mapping of positive
        levels over the channels; ``t_file`` not a string; ``check`` not a mapping or its
        ``reference`` empty; a number, integer or choice outside its range (e.g. ``alpha``
        in (0, 2], ``harmonic`` 0..50, ``online.forgetting`` 0.5..1).
    """
    base = base or HhcSettings()
    check_keys(d, _KEYS, prefix)
    outputs, authority, rate = parse_output_limits(d, control_names, prefix, base)
    channels = tuple(get_name_list(d, "channels", prefix, list(base.channels)))
    for i, c in enumerate(channels):
        if c not in ACCEL_FIELDS:
            raise ConfigError(f"{prefix}.channels[{i}]",
                              f"unknown channel {c!r} (channels: {', '.join(ACCEL_FIELDS)})")
    zs = d.get("z_scale", None)
    if zs is None:
        z_scale = base.z_scale if channels == base.channels else (1.0,) * len(channels)
    else:
        if not isinstance(zs, Mapping):
            raise ConfigError(f"{prefix}.z_scale", "expected a mapping channel -> level")
        check_keys(zs, channels, f"{prefix}.z_scale")
        z_scale = tuple(get_number(zs, c, f"{prefix}.z_scale", minimum=0.0,
                                   exclusive_minimum=True) for c in channels)
    t_file = d.get("t_file", base.t_file)
    if not isinstance(t_file, str):
        raise ConfigError(f"{prefix}.t_file", f"expected a path string, got {t_file!r}")
    on = d.get("online") or {}
    check_keys(on, _ONLINE_KEYS, f"{prefix}.online")
    po = f"{prefix}.online"
    ck = d.get("check") or {}
    if not isinstance(ck, Mapping):
        raise ConfigError(f"{prefix}.check", "expected a mapping")
    check_keys(ck, _CHECK_KEYS, f"{prefix}.check")
    pc = f"{prefix}.check"
    ref = ck.get("reference", base.check_reference)
    if not isinstance(ref, str) or not ref:
        raise ConfigError(f"{pc}.reference",
                          f"expected model, none, oracle or the path of a T file, got {ref!r}")
    online = get_choice(ck, "online", ONLINE_RECHECKS, pc, base.check_online)
    if ref == "oracle":         # shorthand: the model reference, re-checked online too
        ref, online = "model", "oracle"
    return HhcSettings(
        enabled=get_bool(d, "enabled", prefix, base.enabled),
        switch_on_time_s=get_number(d, "switch_on_time_s", prefix, base.switch_on_time_s,
                                    minimum=0.0),
        fade_time_s=get_number(d, "fade_time_s", prefix, base.fade_time_s, minimum=0.0,
                               maximum=10.0),
        outputs=outputs, authority_rad=tuple(authority), rate_limit_rad_s=tuple(rate),
        stale_after_periods=get_int(d, "stale_after_periods", prefix, base.stale_after_periods,
                                    minimum=1, maximum=100000),
        harmonic=get_int(d, "harmonic", prefix, base.harmonic, minimum=0, maximum=50),
        channels=channels, z_scale=tuple(z_scale),
        u_scale_rad=get_number(d, "u_scale_rad", prefix, base.u_scale_rad, minimum=0.0,
                               exclusive_minimum=True),
        control_weight=get_number(d, "control_weight", prefix, base.control_weight, minimum=0.0),
        rate_weight=get_number(d, "rate_weight", prefix, base.rate_weight, minimum=0.0),
        alpha=get_number(d, "alpha", prefix, base.alpha, minimum=0.0, exclusive_minimum=True,
                         maximum=2.0),
        update_every_revs=get_int(d, "update_every_revs", prefix, base.update_every_revs,
                                  minimum=1, maximum=1000),
        settle_revs=get_int(d, "settle_revs", prefix, base.settle_revs, minimum=0, maximum=1000),
        t_file=t_file,
        identification=get_choice(d, "identification", ("offline", "online"), prefix,
                                  base.identification),
        forgetting=get_number(on, "forgetting", po, base.forgetting, minimum=0.5, maximum=1.0),
        dither_rad=get_number(on, "dither_rad", po, base.dither_rad, minimum=0.0, maximum=0.05),
        dither_updates=get_int(on, "dither_updates", po, base.dither_updates, minimum=0,
                               maximum=10**9),
        prior_u_rad=get_number(on, "prior_u_rad", po, base.prior_u_rad, minimum=0.0,
                               exclusive_minimum=True),
        seed=get_int(on, "seed", po, base.seed, minimum=0, maximum=2**63 - 1),
        check_reference=ref,
        check_sampling=get_choice(ck, "sampling", CHECK_SAMPLINGS, pc, base.check_sampling),
        check_on_fail=get_choice(ck, "on_fail", ("refuse", "warn"), pc, base.check_on_fail),
        check_uncertainty_se=get_number(ck, "uncertainty_se", pc, base.check_uncertainty_se,
                                        minimum=0.0, maximum=10.0),
        check_draws=get_int(ck, "draws", pc, base.check_draws, minimum=0, maximum=100000),
        check_online=online,
    )


def load_hhc_settings(path, control_names, overrides: Mapping | None = None,
                      base: HhcSettings | None = None) -> HhcSettings:
    """Read the ``hhc`` section of a YAML file, with ``overrides`` merged on top.

    Parameters
    ----------
    path : str or Path
        The YAML file; its only top-level key may be ``hhc``.
    control_names : sequence of str
        The plant's control names.
    overrides : Mapping, optional
        Keys merged over the section (a scenario's ``hhc:``).
    base : HhcSettings, optional
        The values the file leaves out: the scenario loader passes the FS-LQR controller's
        switch-on, fade, limits and watchdog, so both controllers fly under the same
        supervision unless hhc.yaml says otherwise.

    Returns
    -------
    HhcSettings

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed, has another top-level key, or a value is
        refused by :func:`parse_hhc_settings`.
    """
    d = load_yaml(path)
    check_keys(d, {"hhc"})
    section = d.get("hhc") or {}
    if overrides:
        section = deep_merge(section, overrides)
    return parse_hhc_settings(section, control_names, base=base)


def hhc_settings_to_dict(s: HhcSettings) -> dict:
    """Plain-data form of the settings (the ``hhc`` section of a run record, node parameters).

    Parameters
    ----------
    s : HhcSettings

    Returns
    -------
    dict
        The keys :func:`parse_hhc_settings` reads, so that parsing it gives ``s`` back.
    """
    return {"enabled": s.enabled, "switch_on_time_s": s.switch_on_time_s,
            "fade_time_s": s.fade_time_s, "outputs": list(s.outputs),
            "authority_rad": list(s.authority_rad), "rate_limit_rad_s": list(s.rate_limit_rad_s),
            "stale_after_periods": s.stale_after_periods, "harmonic": s.harmonic,
            "channels": list(s.channels), "z_scale": dict(zip(s.channels, s.z_scale)),
            "u_scale_rad": s.u_scale_rad, "control_weight": s.control_weight,
            "rate_weight": s.rate_weight, "alpha": s.alpha,
            "update_every_revs": s.update_every_revs, "settle_revs": s.settle_revs,
            "t_file": s.t_file, "identification": s.identification,
            "online": {"forgetting": s.forgetting, "dither_rad": s.dither_rad,
                       "dither_updates": s.dither_updates,
                       "prior_u_rad": s.prior_u_rad, "seed": s.seed},
            "check": {"reference": s.check_reference, "sampling": s.check_sampling,
                      "on_fail": s.check_on_fail, "uncertainty_se": s.check_uncertainty_se,
                      "draws": s.check_draws, "online": s.check_online}}
