"""Compiled per-step kernels of the sensor path (numba; no fastmath, so NaN and inf propagate
as in numpy and the nonfinite guards downstream see them).

A 500-Hz step spends most of its time in Python overhead of small-array numpy calls; one
compiled call per step for each stage replaces about twenty. The noise is drawn by the caller
with the run's ``numpy.random.Generator`` in one block, in the same order as separate draws
would take it, so a seed still fixes every stream.
"""
from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

__all__ = ["warm_up", "mbc_matrices", "fuselage_sensing", "blade_sensing", "accel_errors"]


@njit(cache=True)
def mbc_matrices(psi1, L, dL):
    """Fill the MBC transform and its azimuth derivative for blade-1 azimuth ``psi1``, in place.

    Parameters
    ----------
    psi1 : float
        Blade-1 azimuth [rad].
    L : ndarray, shape (N, N)
        Output: ``blade_j = sum_i L[j, i] mbc_i`` with columns 1, cos psi_j, sin psi_j,
        ..., cos K psi_j, sin K psi_j and, for even N, ``(-1)^(j+1)``;
        ``psi_j = psi1 + 2 pi j / N``, j = 0..N-1.
    dL : ndarray, shape (N, N)
        Output: ``dL/dpsi`` [1/rad].

    Returns
    -------
    None
    """
    n = L.shape[0]
    K = (n - 1) // 2
    for j in range(n):
        pj = psi1 + 2.0 * math.pi * j / n
        L[j, 0] = 1.0
        dL[j, 0] = 0.0
        for h in range(1, K + 1):
            c = math.cos(h * pj)
            s = math.sin(h * pj)
            L[j, 2 * h - 1] = c
            L[j, 2 * h] = s
            dL[j, 2 * h - 1] = -h * s
            dL[j, 2 * h] = h * c
        if n % 2 == 0:
            L[j, n - 1] = 1.0 if j % 2 == 1 else -1.0
            dL[j, n - 1] = 0.0


@njit(cache=True)
def fuselage_sensing(x, state_idx, yaw, noise, at, out):
    """The fuselage state sensors: ``out <- [x[state_idx], yaw]`` plus noise, in place.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Model state.
    state_idx : ndarray of int, shape (8,)
        Indices of u, v, w, p, q, r, phi, theta in ``x``.
    yaw : float
        psi [rad].
    noise : ndarray
        The step's scaled noise block.
    at : int
        Offset of the 9 fuselage noise values in ``noise``; -1: noise-free.
    out : ndarray, shape (9,)
        Output, FUSELAGE_FIELDS order [ft/s x3, rad/s x3, rad x3].

    Returns
    -------
    None
    """
    for i in range(state_idx.shape[0]):
        out[i] = x[state_idx[i]]
    out[state_idx.shape[0]] = yaw
    if at >= 0:
        for i in range(out.shape[0]):
            out[i] += noise[at + i]


@njit(cache=True)
def blade_sensing(psi1, omega, mbc_true, mbc_rate_true, noise, at_flap, at_rate, winv,
                  L, dL, tmp, blade_flap, blade_flap_rate, mbc, mbc_rate):
    """The blade flap sensors and the MBC coordinates the aircraft computes from them.

    ``blade = L mbc + n_b``; ``blade' = L mbc' + Omega dL mbc + n_r`` (the rotating-frame
    derivative); then ``mbc = L^-1 blade`` and ``mbc' = L^-1 (blade' - Omega dL mbc)``,
    with ``L^-1 = diag(winv) L^T``.

    Parameters
    ----------
    psi1 : float
        Blade-1 azimuth [rad].
    omega : float
        Rotor speed [rad/s].
    mbc_true, mbc_rate_true : ndarray, shape (N,)
        True MBC coordinates [rad] and rates [rad/s].
    noise : ndarray, shape (k,)
        The step's scaled noise block.
    at_flap, at_rate : int
        Offsets of the blade flap noise [rad] and the rate noise [rad/s], N values each,
        in ``noise``; -1: that noise is off.
    winv : ndarray, shape (N,)
        1/N, 2/N, ..., (1/N for the last column of an even N).
    L, dL : ndarray, shape (N, N)
        Scratch for the transform.
    tmp : ndarray, shape (N,)
        Scratch.
    blade_flap, blade_flap_rate, mbc, mbc_rate : ndarray, shape (N,)
        Outputs [rad, rad/s, rad, rad/s].

    Returns
    -------
    None
    """
    n = L.shape[0]
    mbc_matrices(psi1, L, dL)
    for j in range(n):
        a = 0.0
        b = 0.0
        for i in range(n):
            a += L[j, i] * mbc_true[i]
            b += L[j, i] * mbc_rate_true[i] + omega * dL[j, i] * mbc_true[i]
        blade_flap[j] = a + (noise[at_flap + j] if at_flap >= 0 else 0.0)
        blade_flap_rate[j] = b + (noise[at_rate + j] if at_rate >= 0 else 0.0)
    for i in range(n):
        a = 0.0
        for j in range(n):
            a += L[j, i] * blade_flap[j]
        mbc[i] = winv[i] * a
    for j in range(n):          # the rotating-frame rate with the computed mbc's part removed
        d = 0.0
        for q in range(n):
            d += dL[j, q] * mbc[q]
        tmp[j] = blade_flap_rate[j] - omega * d
    for i in range(n):
        a = 0.0
        for j in range(n):
            a += L[j, i] * tmp[j]
        mbc_rate[i] = winv[i] * a


@njit(cache=True)
def accel_errors(raw, bias, noise, lsb, ring, head):
    """Bias, noise and quantisation on ``raw``, into the delay ring.

    Parameters
    ----------
    raw : ndarray, shape (6,)
        Sensor-point value.
    bias, noise : ndarray, shape (6,)
        [unit]; ``noise`` already scaled.
    lsb : ndarray, shape (6,)
        Quantisation step [unit]; 0 = none (round half to even, as numpy's round).
    ring : ndarray, shape (d + 1, 6)
        Delay ring for a delay of d steps; row ``head`` is written.
    head : int
        Row to write.

    Returns
    -------
    int
        The new head; the delayed output is ``ring[new_head]``.
    """
    for i in range(raw.shape[0]):
        v = raw[i] + bias[i] + noise[i]
        if lsb[i] > 0.0:
            v = np.rint(v / lsb[i]) * lsb[i]
        ring[head, i] = v
    return (head + 1) % ring.shape[0]


@functools.cache   # once per process
def warm_up() -> None:
    """Compile (or load from numba's on-disk cache) every kernel for the simulator's types.

    Called once per process (cached), so that the first real step is not late by the
    compile time.

    Returns
    -------
    None
    """
    f = np.zeros
    i = np.zeros(1, dtype=np.int64)
    n = 3
    fuselage_sensing(f(8), i, 0.0, f(9), -1, f(9))
    blade_sensing(0.0, 1.0, f(n), f(n), f(2 * n), -1, -1, f(n), f((n, n)), f((n, n)), f(n),
                  f(n), f(n), f(n), f(n))
    accel_errors(f(6), f(6), f(6), f(6), f((1, 6)), 0)
