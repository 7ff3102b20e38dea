"""N/rev and 2N/rev levels over the windows, their errors, floors and attenuations.

Floor rule: a level below :data:`FLOOR_SIGMAS` times its standard error is a
noise floor. With the "after" level at its floor the attenuation is only
bounded: ``attenuation_db = floor_db = 20 log10(before / (3 se_after))``,
``floor_limited`` true (report: "≥ X dB, floor").
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS, COMMAND_FIELDS, CONTROL_NAMES

from .harmonics import harmonic_fit

FLOOR_SIGMAS = 3.0
MIN_SAMPLES = 16

#: Unit of each acceleration: three linear [ft/s^2], then three angular [rad/s^2].
AXIS_UNITS = {ax: 'ft/s^2' if i < 3 else 'rad/s^2' for i, ax in enumerate(ACCEL_FIELDS)}
#: Report name -> SwashplateCommand field.
CONTROLS = dict(zip(CONTROL_NAMES, COMMAND_FIELDS))


def db(num, den):
    """``20 log10(num/den)`` or None."""
    if num is None or den is None or not (num > 0 and den > 0):
        return None
    return 20.0 * math.log10(num / den)


def in_window(t, window):
    return (t >= window[0]) & (t < window[1])


def window_levels(t, y, window, w, phase0) -> dict | None:
    """N/rev and 2N/rev amplitude, phase and standard errors over ``[t0, t1)``, or None.

    ``y`` may be (n,) or (n, m); values are then arrays over the m columns.
    """
    if window is None:
        return None
    m = in_window(t, window)
    if int(m.sum()) < MIN_SAMPLES:
        return None
    f = harmonic_fit(t[m], y[m], w, (1, 2), phase0=phase0)
    # MIN_SAMPLES always leaves the fit enough samples for its standard errors; NaN (the
    # fit's "cannot be estimated") if a caller ever asks for fewer
    se = f.amplitude_se if f.amplitude_se is not None else np.full_like(f.amplitude, np.nan)
    return {'n_rev': f.amplitude[0], 'n_rev_se': se[0], 'phase': f.phase[0],
            'two_n_rev': f.amplitude[1], 'two_n_rev_se': se[1]}


def _f(v):
    return None if v is None else float(v)


def axis_entry(before: dict | None, after: dict | None, unit: str) -> dict:
    """One axis' JSON entry from the before/after levels of one channel (scalars)."""
    g = (lambda d, k: None if d is None else _f(d[k]))
    b, sb, a, sa = g(before, 'n_rev'), g(before, 'n_rev_se'), g(after, 'n_rev'), g(after, 'n_rev_se')
    floor_db = db(b, None if sa is None else FLOOR_SIGMAS * sa)
    floor_limited = None if a is None or sa is None else bool(a < FLOOR_SIGMAS * sa)
    before_floor = None if b is None or sb is None else bool(b < FLOOR_SIGMAS * sb)
    if before_floor:
        att = None  # noise over noise: no attenuation to report
    elif floor_limited:
        att = floor_db
    else:
        att = db(b, a)
    bp, ap = g(before, 'phase'), g(after, 'phase')
    return {
        'n_rev_before': b, 'n_rev_before_se': sb, 'n_rev_after': a, 'n_rev_after_se': sa,
        'attenuation_db': att, 'floor_db': floor_db, 'floor_limited': floor_limited,
        'before_floor_limited': before_floor,
        'two_n_rev_before': g(before, 'two_n_rev'), 'two_n_rev_before_se': g(before, 'two_n_rev_se'),
        'two_n_rev_after': g(after, 'two_n_rev'), 'two_n_rev_after_se': g(after, 'two_n_rev_se'),
        'two_n_rev_change_db': db(g(after, 'two_n_rev'), g(before, 'two_n_rev')),
        'phase_before_deg': None if bp is None else math.degrees(bp),
        'phase_after_deg': None if ap is None else math.degrees(ap),
        'unit': unit,
    }


def _column(levels: dict | None, i: int) -> dict | None:
    return None if levels is None else {k: v[i] for k, v in levels.items()}


def channel_axes(series, windows, w, phase0, axes) -> dict:
    """``{axis: axis_entry}`` of one channel; all axes fitted in one least-squares solve."""
    Y = np.column_stack([series.y[ax] for ax in axes])
    lb = window_levels(series.t, Y, windows.before, w, phase0)
    la = window_levels(series.t, Y, windows.after, w, phase0)
    return {ax: axis_entry(_column(lb, i), _column(la, i), AXIS_UNITS[ax])
            for i, ax in enumerate(axes)}


def control_levels(td, windows, w, phase0) -> dict:
    """Swashplate N/rev and 2N/rev amplitudes [deg] of one command topic."""
    deg = (lambda v: None if v is None else math.degrees(float(v)))
    Y = np.column_stack([td[fld] for fld in CONTROLS.values()])
    lb = window_levels(td.t, Y, windows.before, w, phase0)
    la = window_levels(td.t, Y, windows.after, w, phase0)
    out = {}
    for i, name in enumerate(CONTROLS):
        b, a = _column(lb, i), _column(la, i)
        out[name] = {'n_rev_before_deg': deg(b and b['n_rev']), 'n_rev_after_deg': deg(a and a['n_rev']),
                     'two_n_rev_before_deg': deg(b and b['two_n_rev']),
                     'two_n_rev_after_deg': deg(a and a['two_n_rev']),
                     'phase_after_deg': deg(a and a['phase'])}
    return out
