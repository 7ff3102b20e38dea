"""N/rev and 2N/rev levels over the windows, their errors, intervals and attenuations.

Every amplitude carries its 95 % interval (``n_rev_*_ci95``, Rice at small SNR) and the
attenuation ``attenuation_db = 20 log10(before / after)`` (the point estimate) its 95 %
interval ``attenuation_ci95_db = [lo, hi]`` carrying both windows' uncertainty
(:mod:`.bounds`). Where the after level cannot be told from zero the attenuation is only
bounded: ``hi`` is None, ``bound = "lower_95"`` and the headline is "≥ lo dB at 95 %";
else ``bound = "two_sided"``. ``floor_db = 20 log10(before / (3 se_after))`` is kept as a
diagnostic of the noise floor (it is not a bound). A before level below
:data:`FLOOR_SIGMAS` se has no attenuation (noise over noise).
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common.interfaces import ACCEL_FIELDS, COMMAND_FIELDS, CONTROL_NAMES

from .bounds import amplitude_interval, attenuation_interval
from .harmonics import harmonic_fit

FLOOR_SIGMAS = 3.0
MIN_SAMPLES = 16

#: Unit of each acceleration: three linear [ft/s^2], then three angular [rad/s^2].
AXIS_UNITS = {ax: 'ft/s^2' if i < 3 else 'rad/s^2' for i, ax in enumerate(ACCEL_FIELDS)}
#: Report name -> SwashplateCommand field.
CONTROLS = dict(zip(CONTROL_NAMES, COMMAND_FIELDS))


def db(num, den):
    """``20 log10(num / den)`` [dB], or None.

    Parameters
    ----------
    num, den : float or None

    Returns
    -------
    float or None
        None if either is None or not > 0.
    """
    if num is None or den is None or not (num > 0 and den > 0):
        return None
    return 20.0 * math.log10(num / den)


def in_window(t, window):
    """Mask of the samples in the half-open window ``[t0, t1)``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    window : tuple of 2 float
        ``(t0, t1)`` [s].

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    return (t >= window[0]) & (t < window[1])


def window_levels(t, y, window, w, phase0) -> dict | None:
    """N/rev and 2N/rev amplitude, phase and standard errors over ``[t0, t1)``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s].
    y : ndarray, shape (n,) or (n, m)
        Signal(s); with m columns the values are arrays over the columns.
    window : tuple of 2 float or None
        ``(t0, t1)`` [s].
    w : float
        N/rev frequency [rad/s].
    phase0 : float
        Phase of the reference at ``t = 0`` [rad].

    Returns
    -------
    dict or None
        ``n_rev``, ``n_rev_se``, ``phase`` [rad], ``two_n_rev``, ``two_n_rev_se`` [unit
        of y]; None if ``window`` is None or holds fewer than :data:`MIN_SAMPLES`
        samples.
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
    """One axis' JSON entry from the before/after levels of one channel.

    Parameters
    ----------
    before, after : dict or None
        Scalar levels of :func:`window_levels` (None: the window is missing).
    unit : str
        Unit of the axis, reported as ``unit``.

    Returns
    -------
    dict
        Levels, standard errors and 95 % intervals before and after; the attenuation,
        its interval and ``bound`` (None when either level is unusable or the before
        level is below :data:`FLOOR_SIGMAS` se); ``floor_db`` (a diagnostic, not a
        bound); the 2N/rev levels and change [dB]; phases [deg].
    """
    g = (lambda d, k: None if d is None else _f(d[k]))
    b, sb, a, sa = g(before, 'n_rev'), g(before, 'n_rev_se'), g(after, 'n_rev'), g(after, 'n_rev_se')
    floor_db = db(b, None if sa is None else FLOOR_SIGMAS * sa)
    before_floor = None if b is None or sb is None else bool(b < FLOOR_SIGMAS * sb)
    att = ci = bound = None
    if not before_floor and _usable(b, sb) and _usable(a, sa):
        # (before_floor: noise over noise, no attenuation to report)
        att, lo, hi, bound = attenuation_interval(b, sb, a, sa)
        ci = [lo, hi]
    bp, ap = g(before, 'phase'), g(after, 'phase')
    return {
        'n_rev_before': b, 'n_rev_before_se': sb, 'n_rev_after': a, 'n_rev_after_se': sa,
        'n_rev_before_ci95': _ci(b, sb), 'n_rev_after_ci95': _ci(a, sa),
        'attenuation_db': att, 'attenuation_ci95_db': ci, 'bound': bound,
        'floor_db': floor_db, 'floor_limited': None if bound is None else bound == 'lower_95',
        'before_floor_limited': before_floor,
        'two_n_rev_before': g(before, 'two_n_rev'), 'two_n_rev_before_se': g(before, 'two_n_rev_se'),
        'two_n_rev_after': g(after, 'two_n_rev'), 'two_n_rev_after_se': g(after, 'two_n_rev_se'),
        'two_n_rev_change_db': db(g(after, 'two_n_rev'), g(before, 'two_n_rev')),
        'phase_before_deg': None if bp is None else math.degrees(bp),
        'phase_after_deg': None if ap is None else math.degrees(ap),
        'unit': unit,
    }


def _usable(v, se) -> bool:
    return v is not None and se is not None and v > 0 and se > 0 and math.isfinite(se)


def _ci(v, se):
    """``[lo, hi]`` 95 % interval of an amplitude, or None."""
    if not _usable(v, se):
        return None
    lo, hi = amplitude_interval(v, se)
    return [float(lo), float(hi)]


def _column(levels: dict | None, i: int) -> dict | None:
    return None if levels is None else {k: v[i] for k, v in levels.items()}


def channel_axes(series, windows, w, phase0, axes) -> dict:
    """``{axis: axis_entry}`` of one channel; all axes fitted in one least-squares solve.

    Parameters
    ----------
    series : Series
        The channel (``t`` and ``y`` per axis).
    windows : Windows
        Gives the ``before`` and ``after`` windows.
    w : float
        N/rev frequency [rad/s].
    phase0 : float
        Phase reference [rad].
    axes : sequence of str
        Axes of :data:`AXIS_UNITS` to report.

    Returns
    -------
    dict of str to dict

    Raises
    ------
    KeyError
        If an axis is not in ``series.y`` or :data:`AXIS_UNITS`.
    """
    Y = np.column_stack([series.y[ax] for ax in axes])
    lb = window_levels(series.t, Y, windows.before, w, phase0)
    la = window_levels(series.t, Y, windows.after, w, phase0)
    return {ax: axis_entry(_column(lb, i), _column(la, i), AXIS_UNITS[ax])
            for i, ax in enumerate(axes)}


def control_levels(td, windows, w, phase0) -> dict:
    """Swashplate N/rev and 2N/rev amplitudes and the after phase, in degrees, of one command topic.

    Parameters
    ----------
    td : TopicData
        A SwashplateCommand topic (the fields of :data:`CONTROLS`, in rad).
    windows : Windows
    w : float
        N/rev frequency [rad/s].
    phase0 : float
        Phase reference [rad].

    Returns
    -------
    dict of str to dict
        Per control name: ``n_rev_before_deg``, ``n_rev_after_deg``,
        ``two_n_rev_before_deg``, ``two_n_rev_after_deg``, ``phase_after_deg`` (None
        where a window has too few samples).

    Raises
    ------
    KeyError
        If the topic lacks a command field.
    """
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
