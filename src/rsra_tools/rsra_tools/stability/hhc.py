"""The HHC's convergence under plant perturbations (pure: no rclpy).

The HHC (``vibration_controller.hhc``) updates once per revolution,
``u+ = u - K z - L u`` with ``K, L`` from the T it flies (identified on the nominal plant,
:func:`rsra_tools.studies.t_matrix.nominal_t_file`). On a plant whose true quasi-static
matrix is ``T_p`` the error map per update is ``I - K T_p - L``; the update converges iff its
spectral radius (:func:`vibration_controller.hhc.update.convergence_radius`) is below 1.

Here ``T_p`` is IDENTIFIED on each perturbed plant, as the flown T was on the nominal one
(:func:`rsra_tools.studies.t_matrix.identify_t` in process on the nonlinear plant, cached
by content), at each perturbation's probe size in each direction (``PROBES``). A nonlinear
identification per trial value makes a bisection too slow for the table (tens of seconds
each), so the table gives the radius at those sizes.
"""
from __future__ import annotations

import math

import numpy as np

from rsra_tools.stability.perturb import PERTURBATIONS, perturbed_scenario

__all__ = ["PROBES", "hhc_convergence_table", "hhc_markdown", "update_radius"]

#: Perturbation sizes [their units] the HHC's convergence is evaluated at (each direction):
#: the robust set of issue 27 (Omega 2 %, lag damper 20 %, weight 5 %, hub 0.5 ft) and
#: comparable uncertainties of the others.
PROBES = {"omega": 2.0, "lag_damper": 20.0, "lock_number": 10.0, "air_density": 10.0,
          "ixx": 20.0, "iyy": 20.0, "weight": 5.0, "hub_height": 0.5, "accel_delay": 2.0,
          "command_delay": 2.0}


def update_radius(settings, T_flown: np.ndarray, T_plant: np.ndarray) -> float:
    """Spectral radius of the HHC's error map with the gains of ``T_flown`` on ``T_plant``.

    Parameters
    ----------
    settings : HhcSettings
        The HHC settings (weights, ``alpha``, rate weight) the gains are made from.
    T_flown : ndarray, shape (2 n_out, 2 m)
        The quasi-static matrix the gains are designed on (``m`` harmonic inputs, cosine and
        sine).
    T_plant : ndarray, same shape as ``T_flown``
        The true plant's matrix the update acts on.

    Returns
    -------
    float
        Spectral radius of ``I - K T_plant - L`` (< 1: the update converges).
    """
    from vibration_controller.hhc.update import convergence_radius, rate_weight, weights
    m = T_flown.shape[1] // 2
    Wz, Wu = weights(settings, m)
    return convergence_radius(T_flown, T_plant, Wz, Wu, settings.alpha,
                              rate_weight(settings, m))


def _identified_T(sc) -> np.ndarray:
    from rsra_tools.studies.t_matrix import cached_t_file
    from vibration_controller.hhc import TMatrix
    return TMatrix.load(cached_t_file(sc, sc.hhc_settings, {})).T


def hhc_convergence_table(sc, names=None, *, progress=None) -> dict:
    """The HHC update's convergence radius on the nominal and each perturbed plant.

    Each plant's T is identified on that plant (cached by content) and the flown T's gains
    act on it: the nominal plant, then each perturbation at ``PROBES`` size in both
    directions (delays only lengthened).

    Parameters
    ----------
    sc : Scenario
        An HHC scenario (its ``hhc_settings`` and flown T, :func:`nominal_t_file`).
    names : sequence of str, optional
        Perturbation names (keys of ``PROBES``); default all, blade-element ones only on the
        blade-element plant.
    progress : callable, optional
        ``progress(text)`` called per row.

    Returns
    -------
    dict
        ``t_file``, ``alpha``, ``radius_self`` (flown T on itself), ``radius_nominal``,
        ``T_change_nominal`` (relative Frobenius change), and ``rows``: ``{name, value, text,
        radius, converges, T_change}``, or ``{name, value, text, error}`` when that plant
        does not trim or identify (``TrimError``, ``ConfigError``, ``RuntimeError`` are
        caught).

    Raises
    ------
    KeyError
        A name not in ``PROBES``.
    """
    from rsra_common.config import ConfigError
    from rsra_sim.blade_element.params import TrimError
    from rsra_tools.studies.t_matrix import nominal_t_file
    from vibration_controller.hhc import TMatrix
    t_file = nominal_t_file(sc)
    T = TMatrix.load(t_file).T
    s = sc.hhc_settings
    T_own = _identified_T(sc)
    out = {"t_file": t_file, "alpha": s.alpha, "radius_self": update_radius(s, T, T),
           "radius_nominal": update_radius(s, T, T_own),
           "T_change_nominal": float(np.linalg.norm(T_own - T) / np.linalg.norm(T)),
           "rows": []}
    names = names or [n for n in PROBES if PERTURBATIONS[n].kind != "blade_element"
                      or sc.simulator_settings.plant == "blade_element"]
    for n in names:
        for sign in (-1, 1):
            v = sign * PROBES[n]
            if PERTURBATIONS[n].kind == "delay" and v < 0:
                continue
            row = {"name": n, "value": v, "text": PERTURBATIONS[n].describe(v)}
            try:
                Tp = _identified_T(perturbed_scenario(sc, {n: v}))
                row["radius"] = update_radius(s, T, Tp)
                row["converges"] = bool(row["radius"] < 1.0)
                row["T_change"] = float(np.linalg.norm(Tp - T) / np.linalg.norm(T))
            except (TrimError, ConfigError, RuntimeError) as exc:
                row["error"] = str(exc).splitlines()[0]
            out["rows"].append(row)
            if progress:
                progress(f"  hhc {row['text']} {PERTURBATIONS[n].label}: radius "
                         f"{row.get('radius', math.nan):.3f}")
    return out


def hhc_markdown(h: dict) -> str:
    """The HHC table as Markdown.

    Parameters
    ----------
    h : dict
        A table of :func:`hhc_convergence_table`.

    Returns
    -------
    str
        The Markdown text (no trailing newline).
    """
    lines = [f"HHC update (alpha {h['alpha']:g}) with the T the run flies "
             f"(`{h['t_file'].split('/')[-1]}`, identified on the scenario's nominal plant, "
             f"rsra_tools.studies.t_matrix.nominal_scenario): spectral radius of "
             f"I - K T_p - L, T_p identified on each perturbed plant (< 1 converges). On its "
             f"own T: {h['radius_self']:.3f}; on the T identified on the scenario's plant "
             f"as flown: {h['radius_nominal']:.3f} (||T_p - T|| / ||T|| "
             f"{h['T_change_nominal']:.3f}).", "",
             "| perturbation | change | radius | relative change of T (Frobenius) |", "|---|---|---|---|"]
    for r in h["rows"]:
        p = PERTURBATIONS[r["name"]]
        if "radius" in r:
            lines.append(f"| {p.label} | {r['text']} | {r['radius']:.3f}"
                         f"{'' if r['converges'] else ' (DIVERGES)'} | {r['T_change']:.3f} |")
        else:
            lines.append(f"| {p.label} | {r['text']} | - ({r['error'][:60]}) | - |")
    return "\n".join(lines)
