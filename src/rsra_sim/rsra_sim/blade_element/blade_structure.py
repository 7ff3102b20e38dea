"""The blade the plant flies, as rotating beams (``config/blade_structure.yaml``).

The mass per length, the hinge offset, the radius and the hinge springs come from the
plant's :class:`~rsra_sim.blade_element.params.BladeElementParams` (so the rigid flap and lag
modes are the plant's nu_beta and nu_zeta); the flap and lag bending stiffness tables from the
structure file. Every key is required and checked; a bad value raises
:class:`rsra_common.config.ConfigError` naming the dotted key. Units: ft, lb, slug, rad.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from rsra_common.config import (ConfigError, check_keys, get_int, get_number, get_number_list,
                                parse_yaml_file)

from .beam_modes import RotatingBeam
from .params import BladeElementParams

__all__ = ["BladeStructure", "structure_from_dict", "load_blade_structure", "blade_beams"]


@dataclass(frozen=True)
class BladeStructure:
    """Validated structure file.

    Attributes
    ----------
    flap_r_over_R, flap_ei : ndarray      flapwise EI table [-, lb ft^2]
    lag_r_over_R, lag_ei : ndarray        chordwise EI table [-, lb ft^2]
    n_flap_modes, n_lag_modes : int       modes kept (the rigid one first)
    n_elements : int                      FE elements over the span
    fan_fraction_max : float              fan plot upper rotor speed / nominal
    fan_points : int                      rotor speeds in the fan plot
    """

    flap_r_over_R: np.ndarray
    flap_ei: np.ndarray
    lag_r_over_R: np.ndarray
    lag_ei: np.ndarray
    n_flap_modes: int
    n_lag_modes: int
    n_elements: int
    fan_fraction_max: float
    fan_points: int


def _table(d: Mapping, key: str) -> tuple[np.ndarray, np.ndarray]:
    sec = check_keys(d.get(key), ("r_over_R", "ei_lb_ft2"), key)
    r = np.array(get_number_list(sec, "r_over_R", key, minimum=0.0))
    ei = np.array(get_number_list(sec, "ei_lb_ft2", key, length=r.size, minimum=0.0))
    if r.size < 2:
        raise ConfigError(f"{key}.r_over_R", "expected at least 2 stations")
    if r.size != ei.size:
        raise ConfigError(f"{key}.ei_lb_ft2", f"needs {r.size} entries, one per r_over_R")
    if np.any(np.diff(r) <= 0) or r[0] > 0.0 or r[-1] != 1.0:
        raise ConfigError(f"{key}.r_over_R", "must increase strictly from 0 to 1")
    if np.any(ei <= 0):
        raise ConfigError(f"{key}.ei_lb_ft2", "every stiffness must be > 0")
    return r, ei


def structure_from_dict(d: Mapping) -> BladeStructure:
    """Validate a parsed blade_structure.yaml.

    Parameters
    ----------
    d : mapping
        Keys ``flap``, ``lag`` (``r_over_R``, ``ei_lb_ft2``), ``modes``, ``elements``,
        ``fan_plot``.

    Returns
    -------
    BladeStructure

    Raises
    ------
    ConfigError
        On an unknown or missing key; an EI table with fewer than 2 stations, not one EI
        per station, r/R not strictly increasing from 0 to 1, or an EI not > 0; or modes
        (1..8), elements (8..400), fan plot fraction (0.5..2) or points (3..200) out of range.
    """
    check_keys(d, ("flap", "lag", "modes", "elements", "fan_plot"))
    fr, fe = _table(d, "flap")
    lr, le = _table(d, "lag")
    md = check_keys(d.get("modes"), ("flap", "lag"), "modes")
    fp = check_keys(d.get("fan_plot"), ("omega_fraction_max", "points"), "fan_plot")
    return BladeStructure(
        flap_r_over_R=fr, flap_ei=fe, lag_r_over_R=lr, lag_ei=le,
        n_flap_modes=get_int(md, "flap", "modes", minimum=1, maximum=8),
        n_lag_modes=get_int(md, "lag", "modes", minimum=1, maximum=8),
        n_elements=get_int(d, "elements", minimum=8, maximum=400),
        fan_fraction_max=get_number(fp, "omega_fraction_max", "fan_plot", minimum=0.5,
                                    maximum=2.0),
        fan_points=get_int(fp, "points", "fan_plot", minimum=3, maximum=200))


def load_blade_structure(path: str | Path | None = None) -> BladeStructure:
    """Load and validate ``path`` (default: the shipped config/blade_structure.yaml).

    Parameters
    ----------
    path : str or Path, optional
        The YAML file (empty or None: the shipped one).

    Returns
    -------
    BladeStructure

    Raises
    ------
    ConfigError
        If the file cannot be read or :func:`structure_from_dict` refuses it (naming the file).
    """
    from rsra_common.paths import config_path
    path = Path(path) if path else config_path("blade_structure.yaml")
    return parse_yaml_file(path, structure_from_dict)


def blade_beams(params: BladeElementParams, structure: BladeStructure
                ) -> tuple[RotatingBeam, RotatingBeam]:
    """(flap beam, lag beam) of one blade: the plant's mass ``m(s) = m_avg (1 + k (2 s/L - 1))``
    from the hinge (``e R``) to the tip, the structure file's EI, the plant's hinge springs.

    Parameters
    ----------
    params : BladeElementParams
        Radius, hinge offset, blade mass and taper, flap and lag springs.
    structure : BladeStructure
        The EI tables over r/R.

    Returns
    -------
    flap, lag : RotatingBeam
        Hinged-root beams; the lag one in plane.
    """
    R, e, k = params.radius, params.hinge_offset, params.blade_mass_taper
    m_avg = params.m_blade / (R * (1.0 - e))

    def beam(r_tab: np.ndarray, ei_tab: np.ndarray, spring: float, in_plane: bool
             ) -> RotatingBeam:
        rr = np.union1d(r_tab[r_tab > e], [e, 1.0])
        x = (rr - e) / (1.0 - e)
        return RotatingBeam(r_ft=rr * R, mass_slug_ft=m_avg * (1.0 + k * (2.0 * x - 1.0)),
                            ei_lb_ft2=np.interp(rr, r_tab, ei_tab), root="hinged",
                            hinge_spring_ft_lb_rad=spring, in_plane=in_plane)

    return (beam(structure.flap_r_over_R, structure.flap_ei, params.flap_spring, False),
            beam(structure.lag_r_over_R, structure.lag_ei, params.lag_spring, True))
