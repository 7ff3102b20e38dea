"""Harmonic fits with standard errors, sliding fits and the envelope decay fit.

Pure numpy. Amplitudes are of ``A_k cos(k (omega t + phase0) + phi_k)``.

Standard errors: see :mod:`rsra_common.harmonic_fit` (the fit itself lives there, so that
rsra_sim's tools use the same one).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

# The fit itself lives in rsra_common (shared with rsra_sim's frf tool); re-exported here.
from rsra_common.harmonic_fit import (SE_BAND_FRACTION, SE_EXCLUDE_BINS,  # noqa: F401
                                      SE_MIN_BINS, HarmonicFit, harmonic_fit,
                                      residual_psd_near)


def sliding_harmonic(t, y, omega: float, window_s: float, *, step: int = 1,
                     harmonics: Sequence[float] = (1, 2), phase0: float = 0.0):
    """Harmonic fit over sliding windows (vectorised through cumulative sums).

    Each window fits the ``harmonics`` of ``omega``, a constant and a ramp.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Sample times [s] (near uniform: the window length in samples is taken from the
        median spacing) and the signal.
    omega : float
        Fundamental [rad/s]; the first harmonic's coefficient is returned.
    window_s : float
        Window length [s] (a few cycles of ``omega``); at least ``2 K + 3`` samples.
    step : int
        Window start stride [samples].
    harmonics : sequence of float
        Harmonics fitted in each window (the extra ones keep the first unbiased when the
        window is not a whole number of their cycles).
    phase0 : float
        Phase of the reference at ``t = 0`` [rad].

    Returns
    -------
    t_center : ndarray, shape (n_win,)
        Window mid times [s]; empty if ``n < 2`` or ``n`` is shorter than a window.
    coef : ndarray, complex, shape (n_win,)
        First-harmonic coefficient ``A exp(i phi)`` per window [unit of y].

    Raises
    ------
    numpy.linalg.LinAlgError
        If a window's normal equations are singular (e.g. a constant ``t``).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    n = len(t)
    if n < 2:
        return np.empty(0), np.empty(0, complex)
    dt = np.median(np.diff(t))
    w = max(int(round(window_s / dt)), 2 * len(harmonics) + 3)
    if n < w:
        return np.empty(0), np.empty(0, complex)
    t0 = t[0]
    arg = np.outer(omega * t + phase0, harmonics)
    X = np.column_stack([np.cos(arg), np.sin(arg), np.ones(n), (t - t0)])  # (n, p)
    p = X.shape[1]
    # window sums of X^T X and X^T y from prefix sums: O(n p^2) total
    XX = np.concatenate([np.zeros((1, p, p)), np.cumsum(X[:, :, None] * X[:, None, :], 0)])
    Xy = np.concatenate([np.zeros((1, p)), np.cumsum(X * y[:, None], 0)])
    starts = np.arange(0, n - w + 1, step)
    A = XX[starts + w] - XX[starts]
    B = Xy[starts + w] - Xy[starts]
    beta = np.linalg.solve(A, B[:, :, None])[:, :, 0]
    K = len(harmonics)
    coef = beta[:, 0] - 1j * beta[:, K]
    tc = 0.5 * (t[starts] + t[starts + w - 1])
    return tc, coef


@dataclass
class DecayFit:
    """``c(t) = c_inf + (c0 - c_inf) exp(-(t - t_on)/tau)`` fitted to complex N/rev coefficients.

    Attributes
    ----------
    tau : float
        Time constant [s].
    c0 : complex
        Coefficient at ``t_on`` [unit of the signal].
    c_inf : complex
        Steady-state coefficient.
    rms_residual : float
        RMS of the fit's residual.
    relative_change : float
        ``|c0 - c_inf| / max(|c0|, |c_inf|)``.
    """
    tau: float
    c0: complex
    c_inf: complex
    rms_residual: float
    relative_change: float  # |c0 - c_inf| / max(|c0|, |c_inf|)


def fit_decay(tc, coef, t_on: float, *, tau_bounds=(0.005, 20.0)) -> DecayFit | None:
    """Fit a first-order approach to steady state to a coefficient trajectory.

    The complex coefficient (not its magnitude) is fitted so that a phase change between
    the initial and the residual vibration does not bend the envelope. For fixed tau the
    model is linear in ``c_inf`` and ``c0``; tau is found by a log-spaced grid search
    refined by golden-section search (no scipy.optimize: importing it costs more than the
    whole analysis).

    Parameters
    ----------
    tc : array_like, shape (n,)
        Times [s] (>= t_on).
    coef : array_like, complex, shape (n,)
        Coefficients [unit of the signal].
    t_on : float
        Switch-on time [s].
    tau_bounds : tuple of 2 float
        Search range of tau [s], both > 0.

    Returns
    -------
    DecayFit or None
        None if fewer than 6 points.
    """
    tc = np.asarray(tc, float)
    c = np.asarray(coef, complex)
    if len(tc) < 6:
        return None
    s = tc - t_on

    n = float(len(c))
    sc = c.sum()

    def solve(log_tau):
        # c = c_inf + d x: 2x2 normal equations (x real), far cheaper than an SVD
        x = np.exp(-s / math.exp(log_tau))
        sx, sxx, sxc = x.sum(), x @ x, x @ c
        det = n * sxx - sx * sx
        if not det > 1e-12 * n * max(sxx, 1e-300):  # x ~ constant: c_inf alone
            r = c - sc / n
            return float(np.vdot(r, r).real), (sc / n, 0j)
        c_inf = (sxx * sc - sx * sxc) / det
        d = (n * sxc - sx * sc) / det
        r = c - c_inf - d * x
        return float(np.vdot(r, r).real), (c_inf, d)

    lo, hi = math.log(tau_bounds[0]), math.log(tau_bounds[1])
    grid = np.linspace(lo, hi, 60)
    costs = [solve(g)[0] for g in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    g = (math.sqrt(5) - 1) / 2
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = solve(x1)[0], solve(x2)[0]
    while b - a > 1e-7:
        if f1 < f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - g * (b - a)
            f1 = solve(x1)[0]
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + g * (b - a)
            f2 = solve(x2)[0]
    x = 0.5 * (a + b)
    cost, (c_inf, d) = solve(x)
    tau = math.exp(x)
    c0 = c_inf + d * math.exp(s[0] / tau)  # back to t = t_on
    scale = max(abs(c0), abs(c_inf), 1e-300)
    return DecayFit(tau, complex(c0), complex(c_inf), math.sqrt(cost / len(c)),
                    abs(c0 - c_inf) / scale)


def time_constant(t, y, t_on, w, *, cycles=2.0, phase0=0.0, t_end=None):
    """Time constant of the N/rev coefficient's approach to steady state after ``t_on``.

    Sliding harmonic fits over ``cycles`` N/rev cycles (window starts at or after
    ``t_on``, stride 1/8 window) followed by :func:`fit_decay`.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], n >= 2.
    y : ndarray, shape (n,)
        Signal.
    t_on : float
        Switch-on time [s].
    w : float
        N/rev frequency [rad/s].
    cycles : float
        Sliding window length [N/rev cycles].
    phase0 : float
        Phase of the reference at ``t = 0`` [rad].
    t_end : float, optional
        Last sample time used [s].

    Returns
    -------
    DecayFit or None
        None if fewer than 6 windows fit after ``t_on``.

    Raises
    ------
    ValueError
        If ``t`` has fewer than 2 samples (no sample spacing).
    """
    m = t >= t_on if t_end is None else (t >= t_on) & (t <= t_end)
    window = cycles * 2 * math.pi / w
    dt = float(np.median(np.diff(t)))
    step = max(1, int(round(window / 8 / dt)))
    tc, c = sliding_harmonic(t[m], y[m], w, window, step=step, phase0=phase0)
    return fit_decay(tc, c, t_on)
