"""Physical checks and constraint residuals of ``rsra fit-plant`` (:mod:`.fit_plant`): the
steady hub force per rad of disc tilt, the inertia triangle inequality, the blade weight, the
trim attitude, and the robust closed loop's penalty rows."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["physical_checks", "constraint_residuals"]


def physical_checks(ev, bounds, hub_force: bool = True) -> dict:
    """The physical checks of an evaluated plant; each entry has ``value``, ``ok``, ``expect``.

    Hub force per rad of steady disc tilt (fuselage held: the nonlinear rotor marched to its
    periodic orbit, :func:`rsra_sim.blade_element.trim.steady_cyclic_response`; the free-flight
    linearisation cannot hold the fuselage), the inertia triangle inequality, the blade weight
    [lb] against its constraint, and the trim attitudes [deg] (report only).

    Parameters
    ----------
    ev : Evaluation
        The plant at a point (its ``params`` and ``trim``).
    bounds : FitBounds
        Its ``constraints`` (``blade_weight_lb``).
    hub_force : bool
        Run the (slower) hub-force check; the fit's own evaluations need only the
        constraints.

    Returns
    -------
    dict
        ``hub_force_per_tilt``, ``inertia_triangle``, ``blade_weight_lb``,
        ``trim_attitude_deg``.
    """
    from rsra_sim.blade_element.trim import steady_cyclic_response
    p = ev.params
    out = {}
    tilt = {}
    for inp, (dF, db) in (steady_cyclic_response(p, ev.trim) if hub_force else {}).items():
        t = np.array([-db[0], db[1]])                         # thrust-tilt direction
        mag = float(np.hypot(*dF) / max(np.hypot(*t), 1e-300))
        ang = float(np.degrees(np.arctan2(t[0] * dF[1] - t[1] * dF[0], t @ dF)))
        tilt[inp] = (mag, ang)
    out["hub_force_per_tilt"] = {"value": tilt, "ok": bool(tilt) and all(
                                     0.7 <= m <= 1.4 and abs(a) <= 20 for m, a in tilt.values()),
                                 "expect": "about 1 g per rad, within 20 deg of the tilt"}
    Ixx, Iyy, Izz, Ixz = p.inertia
    I = np.array([[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]])
    principal = np.sort(np.linalg.eigvalsh(I))
    tri = float(principal[0] + principal[1] - principal[2])
    out["inertia_triangle"] = {"value": tri / principal[2], "ok": bool(principal[0] > 0 and tri >= -1e-3 * principal[2]),
                               "expect": "I1 + I2 >= I3 of the principal moments"}
    wb = p.m_blade * p.g
    if "blade_weight_lb" in bounds.constraints:
        lo, hi, _ = bounds.constraints["blade_weight_lb"]
        out["blade_weight_lb"] = {"value": wb, "ok": bool(lo - 1e-3 * (hi - lo) <= wb <= hi + 1e-3 * (hi - lo)),
                                  "expect": f"[{lo:g}, {hi:g}] lb"}
    else:
        out["blade_weight_lb"] = {"value": wb, "ok": True, "expect": "(no constraint)"}
    out["trim_attitude_deg"] = {"value": (math.degrees(ev.trim.theta), math.degrees(ev.trim.phi)),
                                "ok": True, "expect": "F's gravity columns imply +6.7, -4.0 "
                                "(report only)"}
    return out


def constraint_residuals(ev, bounds) -> list:
    """The penalty rows of the objective (100 per unit of normalised violation, zero inside).

    The robust closed loop (one per case, calibration (b) only:
    :func:`.fit_plant_robust.robust_residuals`), the inertia triangle inequality and the blade
    weight.

    Parameters
    ----------
    ev : Evaluation
        The plant at a point, its ``checks`` (:func:`physical_checks`) and ``robust`` filled.
    bounds : FitBounds

    Returns
    -------
    list of float
    """
    from .fit_plant_robust import robust_residuals
    r = []
    if bounds.closed_loop is not None and ev.robust:
        r += robust_residuals(bounds.closed_loop, {k: z for k, (z, _) in ev.robust.items()})
    c = ev.checks
    r.append(100.0 * max(0.0, -c["inertia_triangle"]["value"]))
    if "blade_weight_lb" in bounds.constraints:
        lo, hi, _ = bounds.constraints["blade_weight_lb"]
        wb = c["blade_weight_lb"]["value"]
        r.append(100.0 * (max(0.0, lo - wb) + max(0.0, wb - hi)) / (hi - lo))
    return r
