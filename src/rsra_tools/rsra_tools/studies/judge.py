"""One flat row of figures per run: what ``rsra compare`` tabulates and a sweep collects.

:func:`summary_row` reads the analysis result defensively (the analysis may judge on the
truth topic with ``axes.<axis>.attenuation_db``, ``n_rev_before``, ``n_rev_after``,
``floor_db``...; missing keys give None) and adds the time to 90 % of the final
attenuation, computed here from the N/rev envelope after switch-on: the time until the
N/rev amplitude has made 90 % of its way from the "before" to the "after" level and stays
there (:func:`time_to_fraction`).

Row keys (units in the name): ``att_db.<axis>`` (point estimate), ``att_ci95_lo_db.<axis>``
and ``att_ci95_hi_db.<axis>`` (its 95 % interval; hi None when one-sided),
``att_bound.<axis>`` (``two_sided`` | ``lower_95``), ``n_rev_before.<axis>``,
``n_rev_after.<axis>``, ``two_n_rev_change_db.<axis>``, ``floor_db.<axis>``,
``t90_s.<axis>`` (s after switch-on), ``ctrl_nrev_deg.<control>`` (N/rev amplitude of the
vibration controller's command at steady state), ``diverged``, ``switch_on_s``.
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common import interfaces

__all__ = ["AXES", "CONTROLS", "summary_row", "time_to_fraction", "envelope_source"]

AXES = ("w_dot", "p_dot", "q_dot")
CONTROLS = ("B1s", "theta_C", "A1s")


def _get(d, *keys):
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d


def envelope_source(data, axis: str):
    """The signal judged for one axis: the truth mean over each step if recorded, else the sensor.

    Parameters
    ----------
    data : RunData
        The run's topics (a bag read, or an in-process run).
    axis : str
        One of ``interfaces.ACCEL_FIELDS`` (e.g. ``"w_dot"``).

    Returns
    -------
    t : ndarray
        Times [s] (the truth mean at its step's mid-point).
    y : ndarray
        The acceleration [ft/s^2 or rad/s^2].

    Raises
    ------
    KeyError
        No truth mean (of more than 16 samples) and no accelerometer topic.
    ValueError
        An axis not in ``ACCEL_FIELDS`` (with the truth mean).
    """
    tr = data.topics.get(interfaces.TRUTH)
    if tr is not None and "mean" in tr.fields and len(tr.t) > 16:
        dt = float(np.median(np.diff(tr.t)))
        return tr.t + 0.5 * dt, np.asarray(tr["mean"])[:, interfaces.ACCEL_FIELDS.index(axis)]
    acc = data.topics[interfaces.ACCEL]
    return acc.t, acc[axis]


def time_to_fraction(t: np.ndarray, y: np.ndarray, t_on: float, w_nrev: float,
                     before: float | None, after: float | None, omega: float,
                     phase0: float = 0.0, fraction: float = 0.9) -> float | None:
    """Seconds after ``t_on`` until the N/rev amplitude has made ``fraction`` of its way
    from ``before`` to the final ``after`` and stays there.

    That is the first window end after which every one-revolution sliding fit is
    <= ``before - fraction (before - after)``: the 90 % "rise time" of the attenuation,
    robust to a noise floor.

    Parameters
    ----------
    t, y : ndarray
        Times [s] and the signal (one axis' acceleration).
    t_on : float
        Switch-on time [s].
    w_nrev : float
        The N/rev frequency [rad/s].
    before, after : float or None
        The N/rev amplitude before switch-on and at the end (None: not measured).
    omega : float
        Rotor speed [rad/s] (the sliding window is one revolution).
    phase0 : float
        The N/rev phase at t = 0 [rad].
    fraction : float
        The part of the way from ``before`` to ``after``.

    Returns
    -------
    float or None
        Seconds after ``t_on``; None if never reached, if the level did not fall, or if
        either amplitude is None.
    """
    from rsra_tools.analysis import sliding_harmonic
    if after is None or before is None or not before > after >= 0:
        return None
    m = t >= t_on
    if m.sum() < 16:
        return None
    window = 2 * math.pi / omega
    dt = float(np.median(np.diff(t)))
    step = max(1, int(round(window / 16 / dt)))
    tc, c = sliding_harmonic(t[m], y[m], w_nrev, window, step=step, phase0=phase0)
    if len(tc) == 0:
        return None
    ok = np.abs(c) <= before - fraction * (before - after)
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    i = bad[-1] + 1 if len(bad) else 0
    return float(max(tc[i] + 0.5 * window - t_on, 0.0))


def summary_row(data, result: dict) -> dict:
    """Flat figures of one analysed run (the keys in the module docstring).

    Parameters
    ----------
    data : RunData or None
        The run's topics, for the t90 figures (``None``: they are ``None``).
    result : dict
        The analysis result (:func:`rsra_tools.analysis.analyze`); missing keys give
        ``None``.

    Returns
    -------
    dict
        The row.
    """
    row = {}
    t_on = result.get("switch_on_s")
    omega = result.get("omega_rad_s")
    nb = result.get("n_blades")
    psi0 = 0.0
    rs = data.topics.get(interfaces.ROTOR_STATE) if data is not None else None
    if rs is not None and "azimuth" in rs.fields and omega:
        psi0 = float(np.angle(np.mean(np.exp(1j * (rs["azimuth"] - omega * rs.t)))))
    for ax in AXES:
        a = _get(result, "axes", ax) or {}
        att = a.get("attenuation_db")
        before = a.get("n_rev_before")
        row[f"att_db.{ax}"] = att
        ci = a.get("attenuation_ci95_db") or [None, None]
        row[f"att_ci95_lo_db.{ax}"], row[f"att_ci95_hi_db.{ax}"] = ci[0], ci[1]
        row[f"att_bound.{ax}"] = a.get("bound")
        row[f"n_rev_before.{ax}"] = before
        row[f"n_rev_after.{ax}"] = a.get("n_rev_after")
        row[f"two_n_rev_change_db.{ax}"] = a.get("two_n_rev_change_db")
        row[f"floor_db.{ax}"] = a.get("floor_db")
        t90 = None
        if data is not None and t_on is not None and omega and nb:
            t, y = envelope_source(data, ax)
            t90 = time_to_fraction(t, y, t_on, nb * omega, before, a.get("n_rev_after"),
                                   omega, phase0=nb * psi0)
        row[f"t90_s.{ax}"] = t90
    for c in CONTROLS:
        v = _get(result, "controls", c, "vibration_controller", "n_rev_after_deg")
        if v is None:
            v = _get(result, "controls", c, "n_rev_after_deg")
        row[f"ctrl_nrev_deg.{c}"] = v
    row["diverged"] = bool(_get(result, "sim", "diverged") or False)
    row["switch_on_s"] = t_on
    return row


def attenuation_cell(row: dict, ax: str, fmt=lambda v: f"{v:.1f}") -> str:
    """The headline attenuation of a row: the point estimate, or "≥ lo" where the figure is
    the one-sided 95 % bound (``att_bound.<ax> == "lower_95"``); "-" if none."""
    att, lo = row.get(f"att_db.{ax}"), row.get(f"att_ci95_lo_db.{ax}")
    if row.get(f"att_bound.{ax}") == "lower_95" and isinstance(lo, (int, float)):
        return f"≥ {fmt(lo)}"
    return fmt(att) if isinstance(att, (int, float)) and not isinstance(att, bool) else "-"
