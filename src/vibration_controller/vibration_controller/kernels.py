"""Compiled per-period kernels of the FS-LQR controller (numba; no fastmath, so NaN and inf
behave as in numpy).

At 500 Hz a period's arithmetic is a few dozen flops on vectors of 4–20; one compiled call
per stage replaces the many small numpy calls whose overhead dominated the step.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

__all__ = ["warm_up", "filter_step", "law_output", "limit_output", "all_finite"]


@njit(cache=True)
def filter_step(accel, src, a_prev, Phi, Gamma, z, tmp):
    """Trapezoidal step of the filter bank: ``z <- Phi z + Gamma (a_prev + a_now)``, in place.

    Parameters
    ----------
    accel : ndarray, shape (6,)
        Accelerations [ft/s^2, rad/s^2].
    src : ndarray of int, shape (nf,)
        Index into ``accel`` of the input of each filter.
    a_prev : ndarray, shape (nf,)
        The previous inputs; overwritten with the new ones.
    Phi : ndarray, shape (2 nf, 2 nf)
    Gamma : ndarray, shape (2 nf, nf)
    z : ndarray, shape (2 nf,)
        Filter state, updated in place.
    tmp : ndarray, shape (2 nf,)
        Scratch.

    Returns
    -------
    None
    """
    nz = z.shape[0]
    nf = src.shape[0]
    for r in range(nz):
        a = 0.0
        for c in range(nz):
            a += Phi[r, c] * z[c]
        b = 0.0
        for c in range(nf):
            b += Gamma[r, c] * (a_prev[c] + accel[src[c]])
        tmp[r] = a + b
    for r in range(nz):
        z[r] = tmp[r]
    for c in range(nf):
        a_prev[c] = accel[src[c]]


@njit(cache=True)
def law_output(K, x, rotor, rotor_idx, fuselage, fuselage_idx, use_fuselage, z, n_model, u):
    """``u = K x`` with ``x = [model states; filter states]``, in place.

    The rotor (and, if ``use_fuselage``, fuselage) entries of ``x`` are overwritten from
    ``rotor``/``fuselage`` at their indices, the filter part from ``z``; the other model
    entries (e.g. servo states) are left as they are.

    Parameters
    ----------
    K : ndarray, shape (m, n_aug)
    x : ndarray, shape (n_aug,)
        State vector, written in place.
    rotor : ndarray, shape (len(rotor_idx),)
    rotor_idx : ndarray of int
    fuselage : ndarray, shape (len(fuselage_idx),)
    fuselage_idx : ndarray of int
    use_fuselage : bool
    z : ndarray, shape (n_aug - n_model,)
        Filter states.
    n_model : int
        Number of model states (offset of the filter states in ``x``).
    u : ndarray, shape (m,)
        Output, written in place.

    Returns
    -------
    None
    """
    for i in range(rotor_idx.shape[0]):
        x[rotor_idx[i]] = rotor[i]
    if use_fuselage:
        for i in range(fuselage_idx.shape[0]):
            x[fuselage_idx[i]] = fuselage[i]
    for i in range(z.shape[0]):
        x[n_model + i] = z[i]
    for r in range(u.shape[0]):
        a = 0.0
        for c in range(x.shape[0]):
            a += K[r, c] * x[c]
        u[r] = a


@njit(cache=True)
def limit_output(u_raw, mask, fade, rate_step, authority, u):
    """Rate- and authority-limit the command, in place.

    ``u <- clip(u + clip(fade mask u_raw - u, +-rate_step), +-authority)``.

    Parameters
    ----------
    u_raw : ndarray, shape (m,)
        The law's command [rad].
    mask : ndarray, shape (m,)
        Per-channel multiplier (0 or 1: channels switched off).
    fade : float
        Fade-in factor in [0, 1].
    rate_step : ndarray, shape (m,)
        Largest change per period [rad].
    authority : ndarray, shape (m,)
        Largest magnitude [rad].
    u : ndarray, shape (m,)
        The previous output, overwritten with the new one.

    Returns
    -------
    rate_limited, saturated : bool
        Whether any channel hit its rate or its authority limit.
    """
    rate_limited = False
    saturated = False
    for i in range(u.shape[0]):
        du = u_raw[i] * mask[i] * fade - u[i]
        if abs(du) > rate_step[i]:
            rate_limited = True
        du = min(max(du, -rate_step[i]), rate_step[i])
        ui = u[i] + du
        if abs(ui) > authority[i]:
            saturated = True
        u[i] = min(max(ui, -authority[i]), authority[i])
    return rate_limited, saturated


@njit(cache=True)
def all_finite(a):
    """Whether no entry of a 1-D array is NaN or infinite.

    Parameters
    ----------
    a : ndarray, shape (n,)

    Returns
    -------
    bool
    """
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


@functools.cache   # once per process
def warm_up() -> None:
    """Compile (or load from numba's on-disk cache) every kernel for the controller's types.

    Called once per process (cached), so that the first control period is not late by the
    compile time.

    Returns
    -------
    None
    """
    f = np.zeros
    i = np.zeros(1, dtype=np.int64)
    filter_step(f(6), i, f(1), f((2, 2)), f((2, 1)), f(2), f(2))
    law_output(f((1, 4)), f(4), f(1), i, f(1), i, False, f(2), 2, f(1))
    limit_output(f(1), f(1), 0.0, f(1), f(1), f(1))
    all_finite(f(1))
