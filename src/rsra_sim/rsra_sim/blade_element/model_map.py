"""Blade states -> multiblade coordinates and the paper's 14 model states (numba).

The kernel state holds every blade's own flap angle and rate; the controller, the recorder and
the truth channel see the paper's model states (fuselage perturbations from trim and
beta_0, beta_1c, beta_1s with their rates) and all N multiblade coordinates
(:mod:`rsra_common.mbc`: ``blade = L(psi_1) m``).
"""
from __future__ import annotations

import math

from numba import njit

__all__ = ["mbc_from_blades", "model_states", "FUSELAGE_INDEX"]

FUSELAGE_INDEX = (0, 2, 7, 4, 1, 6, 3, 5)   #: kernel index of the model's u, w, theta, q, v, phi, p, r


@njit(cache=True, inline="always")
def _col(h, even_last, i, N, psi):
    """L[i, j] for MBC column with harmonic code h (0 constant, +k cos k psi, -k sin k psi)."""
    if even_last:
        return 1.0 if (i + 1) % 2 == 0 else -1.0
    if h == 0:
        return 1.0
    if h > 0:
        return math.cos(h * psi)
    return math.sin(-h * psi)


@njit(cache=True, error_model="numpy")
def mbc_from_blades(psi1, N, Om, beta, bdot, bdd, use_bdd, m, md, mdd):
    """MBC coordinates m, rates md (and accelerations mdd if use_bdd) of N blades.

    blade = L m  =>  m = L^-1 beta,  md = L^-1 (beta' - Om L' m),
    mdd = L^-1 (beta'' - 2 Om L' md - Om^2 L'' m)  (L', L'': azimuth derivatives).

    Parameters
    ----------
    psi1 : float
        Blade-1 azimuth [rad]; blade i at ``psi1 + 2 pi i / N``.
    N : int
        Blades.
    Om : float
        Rotor speed [rad/s].
    beta, bdot, bdd : ndarray (N,)
        Blade angles [rad], rates [rad/s], accelerations [rad/s^2] (bdd read only if use_bdd).
    use_bdd : bool
        Also form the accelerations mdd.
    m, md, mdd : ndarray (N,)
        Filled in :func:`rsra_common.mbc.mbc_names` order (mdd zero unless use_bdd).
    """
    even = N % 2 == 0
    # column codes: 0, +1, -1, +2, -2, ... [, even]
    for j in range(N):
        m[j] = 0.0
        md[j] = 0.0
        mdd[j] = 0.0
    # pass 1: m = Linv beta, tmp for rates built per column
    for j in range(N):
        ev = even and j == N - 1
        h = 0 if j == 0 else ((j + 1) // 2 if j % 2 == 1 else -(j // 2))
        wj = (1.0 if (j == 0 or ev) else 2.0) / N
        s = 0.0
        for i in range(N):
            s += _col(h, ev, i, N, psi1 + 2.0 * math.pi * i / N) * beta[i]
        m[j] = wj * s
    # L' m and L'' m per blade, then the rates
    for j in range(N):
        ev = even and j == N - 1
        h = 0 if j == 0 else ((j + 1) // 2 if j % 2 == 1 else -(j // 2))
        wj = (1.0 if (j == 0 or ev) else 2.0) / N
        s1 = 0.0
        for i in range(N):
            psi = psi1 + 2.0 * math.pi * i / N
            dLm = 0.0
            for c in range(1, N - (1 if even else 0)):
                hc = (c + 1) // 2 if c % 2 == 1 else -(c // 2)
                if hc > 0:
                    dLm += -hc * math.sin(hc * psi) * m[c]
                else:
                    dLm += -hc * math.cos(-hc * psi) * m[c]
            s1 += _col(h, ev, i, N, psi) * (bdot[i] - Om * dLm)
        md[j] = wj * s1
    if use_bdd:
        for j in range(N):
            ev = even and j == N - 1
            h = 0 if j == 0 else ((j + 1) // 2 if j % 2 == 1 else -(j // 2))
            wj = (1.0 if (j == 0 or ev) else 2.0) / N
            s2 = 0.0
            for i in range(N):
                psi = psi1 + 2.0 * math.pi * i / N
                dLmd = 0.0
                d2Lm = 0.0
                for c in range(1, N - (1 if even else 0)):
                    hc = (c + 1) // 2 if c % 2 == 1 else -(c // 2)
                    if hc > 0:
                        dLmd += -hc * math.sin(hc * psi) * md[c]
                        d2Lm += -hc * hc * math.cos(hc * psi) * m[c]
                    else:
                        dLmd += -hc * math.cos(-hc * psi) * md[c]
                        d2Lm += -hc * hc * math.sin(-hc * psi) * m[c]
                s2 += _col(h, ev, i, N, psi) * (bdd[i] - 2.0 * Om * dLmd - Om * Om * d2Lm)
            mdd[j] = wj * s2


@njit(cache=True, error_model="numpy")
def model_states(psi1, y, dy, use_dy, N, Om, ref, mbc_ref, x, mbc, mrate, mtmp):
    """The paper's 14 model states (use_dy False) or their derivative (use_dy True).

    Parameters
    ----------
    psi1 : float
        Blade-1 azimuth [rad].
    y : ndarray (ny,)
        Kernel state (blade angles at 9.., rates at 9 + N..).
    dy : ndarray (ny,)
        Its derivative (read only if use_dy).
    use_dy : bool
        False: states into x; True: their derivatives.
    N : int
        Blades.
    Om : float
        Rotor speed [rad/s].
    ref : ndarray (14,)
        Trim values subtracted from the states (state mode only).
    mbc_ref : ndarray (N,)
        Trim MBC means subtracted from mbc (state mode only).
    x : ndarray (14,)
        Filled: the model states or their derivatives.
    mbc, mrate : ndarray (N,)
        Filled: all N MBC coordinates and rates (mbc minus mbc_ref in state mode only).
    mtmp : ndarray (N,)
        Scratch (the MBC accelerations in derivative mode).
    """
    b = y[9:9 + N]
    bd = y[9 + N:9 + 2 * N]
    if not use_dy:
        mbc_from_blades(psi1, N, Om, b, bd, b, False, mbc, mrate, mtmp)
        for k in range(8):
            x[k] = y[FUSELAGE_INDEX[k]] - ref[k]
        for k in range(3):
            x[8 + k] = mbc[k] - ref[8 + k]
            x[11 + k] = mrate[k]
        for k in range(N):
            mbc[k] -= mbc_ref[k]
    else:
        bdd = dy[9 + N:9 + 2 * N]
        mbc_from_blades(psi1, N, Om, b, bd, bdd, True, mbc, mrate, mtmp)
        for k in range(8):
            x[k] = dy[FUSELAGE_INDEX[k]]
        for k in range(3):
            x[8 + k] = mrate[k]
            x[11 + k] = mtmp[k]


