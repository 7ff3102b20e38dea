"""The robust closed-loop constraint of ``rsra fit-plant`` calibration (b)
(:mod:`.fit_plant`): the paper's observation that its gains flew on GENHEL, stated as

    every closed-loop root s of the scenario's gains + SAS (the discrete loop ``rsra run``
    checks, :func:`rsra_tools.stability.closed_loop.closed_loop`, on the plant's own full
    linearisation) with |Im s| > min_frequency has damping ratio -Re s / |s| >= min_damping,
    on the nominal plant and on each perturbed plant of :func:`cases`.

Perturbations (``objective.closed_loop.perturbations`` of the bounds file): rotor speed
Omega x (1 +/- omega), lag damper x (1 +/- lag_damper), gross weight x (1 +/- weight), hub
height +/- hub_height_ft (the hub moves up or down: body z is down). Cases: the nominal plant,
each parameter one at a time in both directions, and the corners (``corners: all``: 2^n; ``worst``:
the corner of each parameter's worse side one at a time and its n neighbours, which is what
decides a near-linear sensitivity; ``none``).

The residual is ``weight * max(0, min_damping - zeta_min)`` per case: zero inside the
constraint, a penalty of least squares outside it (scipy's least_squares has no inequality
constraints). A plant fitted with it was chosen so that these gains fly: the result is
evidence of consistency, not of the gains' robustness.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from rsra_common.config import ConfigError

__all__ = ["RobustLoopSpec", "LoopCase", "PERTURBATIONS", "parse_robust_loop", "cases",
           "case_overrides", "loop_damping", "robust_residuals", "worst_corner_cases",
           "CHOSEN_TO_FLY"]

#: said wherever a calibration (b) plant is shown
CHOSEN_TO_FLY = ("calibrated to F, G AND to the paper's gains flying (robust constraint: "
                 "zeta >= {zmin:.0%} under the perturbations): chosen so that these gains fly; "
                 "evidence of consistency, not of the gains' robustness")

#: perturbation name -> (blade_element.yaml key, 'scale' or 'offset', sign of 'up')
PERTURBATIONS = {
    "omega": ("rotor.omega_rad_s", "scale", 1.0),
    "lag_damper": ("rotor.lag.damper_ft_lb_s_rad", "scale", 1.0),
    "weight": ("fuselage.weight_lb", "scale", 1.0),
    "hub_height_ft": ("rotor.hub_ft.z", "offset", -1.0),      # up = z more negative
}


@dataclass(frozen=True)
class RobustLoopSpec:
    """``objective.closed_loop`` of a bounds file."""

    scenario: str
    min_damping: float = 0.03
    min_frequency: float = 1.0            # rad/s: roots with |Im s| at or below are not judged
    weight: float = 300.0
    perturbations: dict[str, float] = field(default_factory=dict)   # name -> size (fraction or ft)
    corners: str = "worst"


@dataclass(frozen=True)
class LoopCase:
    """One plant of the robust set: ``signs`` name -> -1 | +1 (absent: nominal)."""

    signs: tuple[tuple[str, int], ...] = ()     # (name, -1 | +1)

    @property
    def label(self) -> str:
        """The case as printed: ``nominal`` or ``omega +, weight -``."""
        if not self.signs:
            return "nominal"
        return ", ".join(f"{n} {'+' if s > 0 else '-'}" for n, s in self.signs)


def parse_robust_loop(obj: object, where: str, path: str) -> RobustLoopSpec | None:
    """The ``objective.closed_loop`` mapping of a bounds file, validated.

    Parameters
    ----------
    obj : object
        The parsed value: ``None``, or a mapping with ``scenario`` and optional
        ``min_damping`` [0, 1] (default 0.03), ``min_frequency_rad_s`` [0, 1e3] rad/s
        (default 1), ``weight`` [0, 1e6] (default 300), ``perturbations`` (name -> size in
        (0, 5], a fraction or ft) and ``corners`` (``all``, ``worst``, ``none``).
    where : str
        The field path of ``obj`` for the error messages.
    path : str
        The bounds file, for the error messages.

    Returns
    -------
    RobustLoopSpec or None
        ``None`` when ``obj`` is ``None``.

    Raises
    ------
    ConfigError
        Not a mapping; an unknown key or perturbation; no scenario name; a number out of its
        range (or a bool); ``perturbations`` not a mapping; a bad ``corners``.
    """
    if obj is None:
        return None
    if not isinstance(obj, Mapping):
        raise ConfigError(where, "expected a mapping {scenario, min_damping, ...} or null", path)
    bad = set(obj) - {"scenario", "min_damping", "min_frequency_rad_s", "weight",
                      "perturbations", "corners"}
    if bad:
        raise ConfigError(f"{where}.{sorted(bad)[0]}", "unknown key", path)
    sc = obj.get("scenario")
    if not isinstance(sc, str) or not sc:
        raise ConfigError(f"{where}.scenario", "expected a scenario name", path)

    def num(k, default, lo, hi):
        v = obj.get(k, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= v <= hi:
            raise ConfigError(f"{where}.{k}", f"expected a number in [{lo:g}, {hi:g}], got {v!r}",
                              path)
        return float(v)
    pert = obj.get("perturbations") or {}
    if not isinstance(pert, Mapping):
        raise ConfigError(f"{where}.perturbations", "expected a mapping name -> size", path)
    sizes = {}
    for name, v in pert.items():
        if name not in PERTURBATIONS:
            raise ConfigError(f"{where}.perturbations.{name}", "unknown perturbation (known: "
                              f"{', '.join(PERTURBATIONS)})", path)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= 5:
            raise ConfigError(f"{where}.perturbations.{name}", "expected a size in (0, 5]", path)
        sizes[name] = float(v)
    corners = obj.get("corners", "worst")
    if corners not in ("all", "worst", "none"):
        raise ConfigError(f"{where}.corners", "expected all, worst or none", path)
    return RobustLoopSpec(sc, num("min_damping", 0.03, 0.0, 1.0),
                          num("min_frequency_rad_s", 1.0, 0.0, 1e3),
                          num("weight", 300.0, 0.0, 1e6), sizes, corners)


def cases(spec: RobustLoopSpec, corners: bool = True) -> list:
    """The nominal case, one at a time (both signs), and every corner if asked.

    Parameters
    ----------
    spec : RobustLoopSpec
        The constraint (its ``perturbations`` and ``corners``).
    corners : bool
        Add every corner (2^n) when ``spec.corners == 'all'`` and there are at least two
        perturbations.

    Returns
    -------
    list of LoopCase
        Nominal first, then one at a time, then the corners.
    """
    names = list(spec.perturbations)
    out = [LoopCase()]
    out += [LoopCase(((n, s),)) for n in names for s in (-1, 1)]
    if corners and spec.corners == "all" and len(names) > 1:
        out += [LoopCase(tuple(zip(names, sg))) for sg in itertools.product((-1, 1),
                                                                            repeat=len(names))]
    return out


def worst_corner_cases(spec: RobustLoopSpec, one_at_a_time: Mapping) -> list:
    """``corners: worst``: the corner of each parameter's worse side and its neighbours.

    Parameters
    ----------
    spec : RobustLoopSpec
        The constraint; nothing unless ``spec.corners == 'worst'`` with two or more
        perturbations.
    one_at_a_time : mapping of str to float
        Case label -> zeta of every one-at-a-time case (the worse side: lower zeta).

    Returns
    -------
    list of LoopCase
        The worst corner, then it with each one sign flipped.

    Raises
    ------
    KeyError
        A one-at-a-time case missing from ``one_at_a_time``.
    """
    names = list(spec.perturbations)
    if spec.corners != "worst" or len(names) < 2:
        return []
    worst = []
    for n in names:
        zm, zp = one_at_a_time[LoopCase(((n, -1),)).label], one_at_a_time[LoopCase(((n, 1),)).label]
        worst.append(-1 if zm < zp else 1)
    out = [LoopCase(tuple(zip(names, worst)))]
    for k in range(len(names)):
        sg = list(worst)
        sg[k] = -sg[k]
        out.append(LoopCase(tuple(zip(names, sg))))
    return out


def case_overrides(spec: RobustLoopSpec, case: LoopCase, physical: Mapping, params) -> dict:
    """blade_element.yaml key -> value of the perturbed plant of ``case``.

    Parameters
    ----------
    spec : RobustLoopSpec
        The perturbation sizes.
    case : LoopCase
        The signs of the perturbations applied.
    physical : mapping of str to float
        The candidate's fitted keys (blade_element.yaml key -> value).
    params : BladeElementParams
        The candidate's parameters, for the keys the fit does not set.

    Returns
    -------
    dict
        ``physical`` with the perturbed keys scaled (``x (1 +- size)``) or offset.
    """
    current = {"rotor.omega_rad_s": float(params.omega),
               "rotor.lag.damper_ft_lb_s_rad": float(params.lag_damper),
               "fuselage.weight_lb": float(params.weight), "rotor.hub_ft.z": float(params.hub[2])}
    out = dict(physical)
    for name, sign in case.signs:
        key, how, up = PERTURBATIONS[name]
        size = spec.perturbations[name]
        v = out.get(key, current[key])
        out[key] = v * (1.0 + sign * size) if how == "scale" else v + up * sign * size
    return out


def loop_damping(cl, min_frequency: float) -> tuple:
    """The least-damped root of a closed loop with ``|Im s| > min_frequency``.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop (its ``s_plane`` roots [1/s]).
    min_frequency : float
        Roots with ``|Im s|`` at or below it [rad/s] are not judged.

    Returns
    -------
    zeta_min : float
        ``-Re s / |s|``; ``inf`` when no root is judged.
    s : complex
        That root (Im >= 0); NaN when there is none.
    """
    s = np.asarray(cl.s_plane)
    s = s[np.isfinite(s) & (np.abs(s.imag) > min_frequency)]
    if s.size == 0:
        return math.inf, complex("nan")
    zeta = -s.real / np.abs(s)
    k = int(np.argmin(zeta))
    return float(zeta[k]), complex(s[k].real, abs(s[k].imag))


def robust_residuals(spec: RobustLoopSpec, zetas: Mapping) -> list:
    """One residual per case: ``weight * max(0, min_damping - zeta)`` (zeta capped at 1).

    Parameters
    ----------
    spec : RobustLoopSpec
    zetas : mapping of str to float
        Case label -> zeta_min.

    Returns
    -------
    list of float
    """
    return [spec.weight * max(0.0, spec.min_damping - min(z, 1.0)) for z in zetas.values()]
