"""Validated parameters of the blade-element plant (``config/blade_element.yaml``).

Every key is required and checked; a bad value raises :class:`rsra_common.config.ConfigError`
naming the dotted key (``rotor.chord_ft``). Derived quantities (hinge offset from the flap
frequency, blade inertia from the Lock number, quadrature) are computed here once, so the
kernel only sees plain arrays. Units: ft, s, rad, slug, lb.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from rsra_common.config import (ConfigError, check_keys, deep_merge, get_bool, get_int,
                                get_number, load_yaml)

__all__ = ["BladeElementParams", "load_blade_element_params", "params_from_dict",
           "TrimError", "MAX_SEGMENTS", "MAX_HINGE_OFFSET", "MAX_ELASTIC_MODES",
           "model_file_omega"]

MAX_SEGMENTS = 64          #: more radial segments than this is refused (cost, no accuracy gain)
MAX_HINGE_OFFSET = 0.2     #: hinge offset bound e/R
MAX_ELASTIC_MODES = 3      #: elastic modes per bending direction (flap, lag) at most


class TrimError(RuntimeError):
    """Trim did not converge; ``residual`` maps equation name -> value [lb | ft lb]."""

    def __init__(self, message: str, residual: dict):
        self.residual = residual
        txt = ", ".join(f"{k} = {v:.4g}" for k, v in residual.items())
        super().__init__(f"{message}; residual per equation: {txt}")


@dataclass(frozen=True)
class BladeElementParams:
    """Physical parameters (as given) and derived blade properties.

    Derived attributes
    ------------------
    omega : rotor speed [rad/s]
    hinge_offset : e/R, from ``nu^2 = 1 + e R S_beta/I_beta + K/(I_beta Omega^2)``
        (``3 e/(2 (1 - e))`` for the uniform blade)
    I_beta, S_beta, m_blade : flap inertia [slug ft^2], first moment [slug ft], mass [slug] of one
        blade about its hinge. Mass per length from the hinge to the tip
        ``m(x) = m_avg (1 + k (2 x - 1))``, ``x = s / L``, ``k = blade_mass_taper`` in [-1, 1]
        (0 uniform, > 0 tip-heavy): ``m = m_avg L``, ``S = m_avg L^2 (1/2 + k/6)``,
        ``I = m_avg L^3 (1/3 + k/6)``
    r_seg, w_seg : quadrature points r/R and weights (sum = B - root_cutout), shape (n_seg,)
    """

    n_blades: int
    radius: float
    chord: float
    twist: float
    root_cutout: float
    tip_loss_B: float
    lock_number: float
    nu_beta: float
    flap_spring: float
    flap_damper: float
    lag_enabled: bool
    lag_spring: float
    lag_damper: float
    lag_damper_limit: float     # blow-off moment of the hydraulic damper [ft lb]; 0 = none
    blade_mass_taper: float
    omega: float
    swash_phase: float
    hub: tuple
    n_seg: int
    lift_slope: float
    stall_angle: float
    stall_blend: float
    cd0: float
    cd1: float
    cd2: float
    rho: float
    g: float
    weight: float
    inertia: tuple          # Ixx, Iyy, Izz, Ixz of the fuselage alone [slug ft^2]
    drag_area: tuple        # f_x, f_y, f_z [ft^2]
    tr_radius: float
    tr_solidity: float
    tr_omega: float
    tr_lift_slope: float
    tr_position: tuple
    dynamic_inflow: bool
    harmonic_scale: float
    radial_exponent: float
    harmonics: tuple        # ((h, cos, sin), ...)
    substeps: int
    trim_speed_kt: float
    trim_tolerance: float
    trim_max_iterations: int
    calibration: str = ""   # what the file was calibrated to (printed by `rsra run`)
    elastic_flap_modes: int = 0     # elastic flap modes beyond the rigid flap (0: rigid)
    elastic_lag_modes: int = 0      # elastic lag modes beyond the rigid lag
    elastic_damping_ratio: float = 0.0   # structural damping of the elastic modes [-]
    # derived
    hinge_offset: float = field(init=False)
    I_beta: float = field(init=False)
    S_beta: float = field(init=False)
    m_blade: float = field(init=False)
    r_seg: np.ndarray = field(init=False, repr=False)
    w_seg: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        R = self.radius
        I_beta = self.rho * self.lift_slope * self.chord * R ** 4 / self.lock_number
        x = self.nu_beta ** 2 - 1.0 - self.flap_spring / (I_beta * self.omega ** 2)
        if x < 0:
            raise ConfigError("rotor.flap_spring_ft_lb_rad",
                              f"the spring alone gives nu_beta above {self.nu_beta:g}/rev")
        k = self.blade_mass_taper
        c = (0.5 + k / 6.0) / (1.0 / 3.0 + k / 6.0)      # L S_beta / I_beta (1.5 uniform)
        e = x / (c + x)                                   # x = e R S_beta / I_beta
        if not 0.0 <= e <= MAX_HINGE_OFFSET:
            raise ConfigError("rotor.flap_frequency_per_rev",
                              f"needs a hinge offset e/R = {e:.4f} outside [0, {MAX_HINGE_OFFSET}]")
        if self.root_cutout < e:
            raise ConfigError("rotor.root_cutout", f"must be >= the hinge offset {e:.4f}")
        L = R * (1.0 - e)
        m_avg = I_beta / (L ** 3 * (1.0 / 3.0 + k / 6.0))   # mean mass per length [slug/ft]
        set_ = object.__setattr__
        set_(self, "hinge_offset", e)
        set_(self, "I_beta", I_beta)
        set_(self, "S_beta", m_avg * L ** 2 * (0.5 + k / 6.0))
        set_(self, "m_blade", m_avg * L)
        xg, wg = np.polynomial.legendre.leggauss(self.n_seg)
        a, b = self.root_cutout, self.tip_loss_B
        set_(self, "r_seg", 0.5 * (b - a) * xg + 0.5 * (a + b))
        set_(self, "w_seg", 0.5 * (b - a) * wg)
        if self.mass_fuselage <= 0:
            raise ConfigError("fuselage.weight_lb", "is below the weight of the blades")
        if self.elastic_lag_modes > 0 and not self.lag_enabled:
            raise ConfigError("elastic.lag_modes", "needs the lag hinge (rotor.lag.enabled)")

    @property
    def mass_total(self) -> float:
        """Aircraft mass ``weight / g`` [slug]."""
        return self.weight / self.g

    @property
    def mass_fuselage(self) -> float:
        """Mass less the blades' [slug]."""
        return self.mass_total - self.n_blades * self.m_blade

    @property
    def solidity(self) -> float:
        """Rotor solidity ``N c / (pi R)`` [-]."""
        return self.n_blades * self.chord / (np.pi * self.radius)

    @property
    def tip_speed(self) -> float:
        """``Omega R`` [ft/s]."""
        return self.omega * self.radius

    @property
    def lag_frequency(self) -> float:
        """nu_zeta [/rev] of the lag hinge, coincident with the flap hinge:
        ``nu_zeta^2 = e R S_beta / I_beta + K_zeta / (I_beta Omega^2)``."""
        x = (self.hinge_offset * self.radius * self.S_beta / self.I_beta
             + self.lag_spring / (self.I_beta * self.omega ** 2))
        return float(np.sqrt(x))

    @property
    def lag_critical_damping(self) -> float:
        """Critical lag damper ``2 I_zeta nu_zeta Omega`` [ft lb s/rad] of this blade, with the
        lag inertia about the (coincident) lag hinge ``I_zeta = I_beta``."""
        return 2.0 * self.I_beta * self.lag_frequency * self.omega

    def thrust_scale(self) -> float:
        """rho pi R^2 (Omega R)^2 [lb per unit C_T]."""
        return self.rho * np.pi * self.radius ** 2 * self.tip_speed ** 2


def _xyz(d, key, prefix):
    p = f"{prefix}.{key}"
    sub = d.get(key)
    if not isinstance(sub, Mapping):
        raise ConfigError(p, "expected a mapping {x, y, z}")
    sub = check_keys(sub, ("x", "y", "z"), p)
    return tuple(get_number(sub, k, p) for k in ("x", "y", "z"))


def params_from_dict(d: Mapping, model_omega: float, source: str | None = None
                     ) -> BladeElementParams:
    """Validate a parsed blade_element.yaml.

    Parameters
    ----------
    d : mapping
        The parsed file (every section required).
    model_omega : float
        Rotor speed [rad/s] used when ``rotor.omega_rad_s`` is 0.
    source : str, optional
        The file it came from, named in the error.

    Returns
    -------
    BladeElementParams

    Raises
    ------
    ConfigError
        Naming the dotted field of the first bad, missing or unknown value (also a fuselage
        lighter than the blades, or elastic lag modes without the lag hinge).
    """
    try:
        return _parse(d, model_omega)
    except ConfigError as exc:
        if source and exc.source is None:
            raise ConfigError(exc.field, exc.reason, source) from None
        raise


_SECTIONS = ("rotor", "airfoil", "atmosphere", "fuselage", "tail_rotor", "inflow", "integration",
             "trim", "calibration")


def _parse(d: Mapping, model_omega: float) -> BladeElementParams:
    """Validate every section of a parsed blade_element.yaml into the parameters."""
    check_keys(d, _SECTIONS + ("elastic",))
    cal = d.get("calibration", "")
    if not isinstance(cal, str):
        raise ConfigError("calibration", "expected a one-line text: what the file is "
                          "calibrated to")
    kw = _parse_rotor(d, model_omega)
    kw.update(_parse_airfoil(d))
    kw.update(_parse_fuselage(d))
    kw.update(_parse_inflow(d))
    kw.update(_parse_run(d))
    kw.update(_parse_elastic(d))
    if kw["tip_loss_B"] <= kw["root_cutout"]:
        raise ConfigError("rotor.tip_loss_B", "must exceed rotor.root_cutout")
    return BladeElementParams(calibration=" ".join(cal.split()), **kw)


def _parse_rotor(d: Mapping, model_omega: float) -> dict:
    """``rotor`` (with ``rotor.lag``): blade geometry, hinge, rotor speed, hub, segments."""
    ro = d.get("rotor")
    ro = check_keys(ro, ("n_blades", "radius_ft", "chord_ft", "twist_rad", "root_cutout", "tip_loss_B",
                         "lock_number", "flap_frequency_per_rev", "flap_spring_ft_lb_rad",
                         "flap_damper_ft_lb_s_rad", "blade_mass_taper", "lag", "omega_rad_s",
                         "swashplate_phase_rad", "hub_ft", "segments"), "rotor")
    P = "rotor"
    lg = check_keys(ro.get("lag"), ("enabled", "spring_ft_lb_rad", "damper_ft_lb_s_rad",
                                    "damper_blowoff_ft_lb"), "rotor.lag")
    om = get_number(ro, "omega_rad_s", P, minimum=0.0, maximum=200.0)
    return dict(
        n_blades=get_int(ro, "n_blades", P, minimum=3, maximum=12),
        radius=get_number(ro, "radius_ft", P, minimum=1.0, maximum=100.0),
        chord=get_number(ro, "chord_ft", P, minimum=0.0, exclusive_minimum=True, maximum=10.0),
        twist=get_number(ro, "twist_rad", P, minimum=-0.6, maximum=0.6),
        root_cutout=get_number(ro, "root_cutout", P, minimum=0.0, maximum=0.5),
        tip_loss_B=get_number(ro, "tip_loss_B", P, minimum=0.8, maximum=1.0),
        lock_number=get_number(ro, "lock_number", P, minimum=1.0, maximum=30.0),
        nu_beta=get_number(ro, "flap_frequency_per_rev", P, minimum=1.0, maximum=1.5),
        flap_spring=get_number(ro, "flap_spring_ft_lb_rad", P, minimum=0.0),
        flap_damper=get_number(ro, "flap_damper_ft_lb_s_rad", P, minimum=0.0),
        blade_mass_taper=get_number(ro, "blade_mass_taper", P, minimum=-1.0, maximum=1.0),
        lag_enabled=get_bool(lg, "enabled", "rotor.lag"),
        lag_spring=get_number(lg, "spring_ft_lb_rad", "rotor.lag", minimum=0.0),
        lag_damper=get_number(lg, "damper_ft_lb_s_rad", "rotor.lag", minimum=0.0),
        lag_damper_limit=get_number(lg, "damper_blowoff_ft_lb", "rotor.lag", minimum=0.0),
        omega=om if om > 0 else float(model_omega),
        swash_phase=get_number(ro, "swashplate_phase_rad", P, minimum=-np.pi, maximum=np.pi),
        hub=_xyz(ro, "hub_ft", P),
        n_seg=get_int(ro, "segments", P, minimum=4, maximum=MAX_SEGMENTS))


def _parse_airfoil(d: Mapping) -> dict:
    """``airfoil`` (polar) and ``atmosphere``."""
    af = check_keys(d.get("airfoil"), ("lift_slope_per_rad", "stall_angle_rad",
                                       "post_stall_blend_rad", "cd0", "cd1", "cd2"), "airfoil")
    A = "airfoil"
    at = check_keys(d.get("atmosphere"), ("density_slug_ft3", "gravity_ft_s2"), "atmosphere")
    return dict(
        lift_slope=get_number(af, "lift_slope_per_rad", A, minimum=1.0, maximum=7.0),
        stall_angle=get_number(af, "stall_angle_rad", A, minimum=0.05, maximum=0.5),
        stall_blend=get_number(af, "post_stall_blend_rad", A, minimum=0.01, maximum=0.5),
        cd0=get_number(af, "cd0", A, minimum=0.0, maximum=0.1),
        cd1=get_number(af, "cd1", A, minimum=-0.1, maximum=0.1),
        cd2=get_number(af, "cd2", A, minimum=0.0, maximum=5.0),
        rho=get_number(at, "density_slug_ft3", "atmosphere", minimum=0.0,
                       exclusive_minimum=True, maximum=0.01),
        g=get_number(at, "gravity_ft_s2", "atmosphere", minimum=0.0, maximum=40.0))


def _parse_fuselage(d: Mapping) -> dict:
    """``fuselage`` (weight, inertia, drag) and ``tail_rotor``."""
    fu = check_keys(d.get("fuselage"), ("weight_lb", "inertia_slug_ft2", "drag_area_ft2"),
                    "fuselage")
    inn = check_keys(fu.get("inertia_slug_ft2"), ("xx", "yy", "zz", "xz"),
                     "fuselage.inertia_slug_ft2")
    ine = tuple(get_number(inn, k, "fuselage.inertia_slug_ft2",
                           minimum=None if k == "xz" else 0.0, exclusive_minimum=k != "xz")
                for k in ("xx", "yy", "zz", "xz"))
    if ine[3] ** 2 >= ine[0] * ine[2]:
        raise ConfigError("fuselage.inertia_slug_ft2.xz", "makes the inertia tensor indefinite")
    dr = check_keys(fu.get("drag_area_ft2"), ("x", "y", "z"), "fuselage.drag_area_ft2")
    tr = check_keys(d.get("tail_rotor"), ("radius_ft", "solidity", "omega_rad_s",
                                          "lift_slope_per_rad", "position_ft"), "tail_rotor")
    T = "tail_rotor"
    return dict(
        weight=get_number(fu, "weight_lb", "fuselage", minimum=0.0, exclusive_minimum=True),
        inertia=ine,
        drag_area=tuple(get_number(dr, k, "fuselage.drag_area_ft2", minimum=0.0)
                        for k in ("x", "y", "z")),
        tr_radius=get_number(tr, "radius_ft", T, minimum=0.0, exclusive_minimum=True,
                             maximum=30.0),
        tr_solidity=get_number(tr, "solidity", T, minimum=0.0, exclusive_minimum=True,
                               maximum=0.5),
        tr_omega=get_number(tr, "omega_rad_s", T, minimum=0.0, exclusive_minimum=True,
                            maximum=1000.0),
        tr_lift_slope=get_number(tr, "lift_slope_per_rad", T, minimum=1.0, maximum=7.0),
        tr_position=_xyz(tr, "position_ft", T))


def _parse_inflow(d: Mapping) -> dict:
    """``inflow``: dynamic inflow switch and the prescribed wake harmonics."""
    fl = check_keys(d.get("inflow"), ("dynamic", "harmonic_scale", "radial_exponent",
                                      "harmonics"), "inflow")
    items = fl.get("harmonics")
    if not isinstance(items, list):
        raise ConfigError("inflow.harmonics", "expected a list of {harmonic, cos, sin}")
    harm = []
    for i, it in enumerate(items):
        pi = f"inflow.harmonics[{i}]"
        it = check_keys(it, ("harmonic", "cos", "sin"), pi)
        harm.append((get_int(it, "harmonic", pi, minimum=1, maximum=60),
                     get_number(it, "cos", pi, minimum=-0.1, maximum=0.1),
                     get_number(it, "sin", pi, minimum=-0.1, maximum=0.1)))
    return dict(
        dynamic_inflow=get_bool(fl, "dynamic", "inflow"),
        harmonic_scale=get_number(fl, "harmonic_scale", "inflow", minimum=0.0, maximum=100.0),
        radial_exponent=get_number(fl, "radial_exponent", "inflow", minimum=0.0, maximum=20.0),
        harmonics=tuple(harm))


def _parse_run(d: Mapping) -> dict:
    """``integration`` (sub-steps) and ``trim``."""
    ig = check_keys(d.get("integration"), ("substeps",), "integration")
    tm = check_keys(d.get("trim"), ("speed_kt", "tolerance", "max_iterations"), "trim")
    # accuracy table: docs/notes/speed.md; the truth channel keeps M >= 8 samples at any count
    return dict(
        substeps=get_int(ig, "substeps", "integration", minimum=1, maximum=64),
        trim_speed_kt=get_number(tm, "speed_kt", "trim", minimum=0.0, maximum=180.0),
        trim_tolerance=get_number(tm, "tolerance", "trim", minimum=0.0, exclusive_minimum=True,
                                  maximum=1e-2),
        trim_max_iterations=get_int(tm, "max_iterations", "trim", minimum=1, maximum=200))


def _parse_elastic(d: Mapping) -> dict:
    """``elastic`` (optional; absent = rigid blades): elastic flap and lag modes kept beyond
    the rigid ones, and their structural damping ratio."""
    if d.get("elastic") is None:
        return {}
    el = check_keys(d.get("elastic"), ("flap_modes", "lag_modes", "damping_ratio"), "elastic")
    return dict(
        elastic_flap_modes=get_int(el, "flap_modes", "elastic", minimum=0,
                                   maximum=MAX_ELASTIC_MODES),
        elastic_lag_modes=get_int(el, "lag_modes", "elastic", minimum=0,
                                  maximum=MAX_ELASTIC_MODES),
        elastic_damping_ratio=get_number(el, "damping_ratio", "elastic", minimum=0.0,
                                         maximum=0.1))


def model_file_omega() -> float:
    """The rotor speed [rad/s] of the shipped design model (config/rsra_hover_model.yaml):
    the one source of Omega when ``rotor.omega_rad_s`` is 0."""
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    return float(load_model(config_path("rsra_hover_model.yaml"))[0].omega)


def load_blade_element_params(path: str | Path | None = None, model_omega: float | None = None,
                              overrides: Mapping | None = None) -> BladeElementParams:
    """Load and validate ``path`` (default: the shipped config/blade_element.yaml; a relative
    path that does not exist is looked up in the shipped config/, e.g.
    ``blade_element_fg_only.yaml``).

    Parameters
    ----------
    path : str or Path, optional
        The parameter file.
    model_omega : float, optional
        Rotor speed [rad/s] used when ``rotor.omega_rad_s`` is 0 (a run passes its model's,
        scaled); None reads the shipped model file's (:func:`model_file_omega`).
    overrides : mapping, optional
        Merged into the file's mapping before it is validated.

    Returns
    -------
    BladeElementParams

    Raises
    ------
    ConfigError
        If the file cannot be read or :func:`params_from_dict` refuses it (naming the file).
    """
    from rsra_common.paths import config_path
    path = Path(path) if path else config_path("blade_element.yaml")
    if not path.is_absolute() and not path.exists() and config_path(str(path)).exists():
        path = config_path(str(path))          # a shipped file by its name in config/
    if model_omega is None:
        model_omega = model_file_omega()
    data = load_yaml(path)
    if overrides:
        data = deep_merge(data, overrides)
    return params_from_dict(data, model_omega, source=str(path))
