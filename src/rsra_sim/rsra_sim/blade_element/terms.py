"""Physical terms of the blade-element kernel shared by the elastic blade (:mod:`.elastic`):
the fuselage's external loads and inertia terms, a body's mass moments in the fuselage block,
the prescribed wake harmonics and the inflow equations. They are the terms of
:func:`.dynamics.derivative` (which keeps its own inline copy, bit for bit) as numba
functions.
"""
from __future__ import annotations

import math

from numba import njit

from .packing import (_DYN, _FX, _FY, _FZ, _HX, _HY, _HZ, _IXX, _IXZ, _IYY, _IZZ, _MF, _OM, _R,
                      _RHO, _TRA, _TRO, _TRR, _TRS, _TRX, _TRY, _TRZ)

__all__ = ["_fuselage_loads", "_add_body_mass", "_wake_harmonics", "_inflow"]


_M0 = 128.0 / (75.0 * math.pi)      # Pitt-Peters apparent-mass factors
_M1 = 16.0 / (45.0 * math.pi)


@njit(cache=True, inline="always")
def _cross(ax, ay, az, bx, by, bz):
    """The cross product of (ax, ay, az) and (bx, by, bz), as a tuple."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, error_model="numpy")
def _fuselage_loads(P, rhs, u, v, w, p, q, r, gx, gy, gz, wvx, wvy, wvz, ltr, thTR):
    """External loads on the fuselage (gravity, drag, tail rotor) and its own inertia terms
    (``- M_f omega x V``, ``- omega x I omega``) into rhs (6,). Returns (T_tail, mu_TR^2,
    lambda_TR total) of the tail rotor."""
    rho = P[_RHO]
    Mf = P[_MF]
    Vm = math.sqrt(u * u + v * v + w * w)
    hq = 0.5 * rho * Vm
    FEx = Mf * gx - hq * P[_FX] * u
    FEy = Mf * gy - hq * P[_FY] * v
    FEz = Mf * gz - hq * P[_FZ] * w
    trx, try_, trz = P[_TRX], P[_TRY], P[_TRZ]
    wt = _cross(p, q, r, trx, try_, trz)
    ORt = P[_TRO] * P[_TRR]
    mu2t = ((u + wt[0]) ** 2 + (w + wt[2]) ** 2) / (ORt * ORt)
    lamt = ltr + (v + wt[1]) / ORt
    CTt = 0.5 * P[_TRS] * P[_TRA] * (thTR * (1.0 / 3.0 + 0.5 * mu2t) - 0.5 * lamt)
    Tt = rho * math.pi * P[_TRR] ** 2 * ORt * ORt * CTt
    FEy += Tt
    mt = _cross(trx, try_, trz, 0.0, Tt, 0.0)
    Ixx, Iyy, Izz, Ixz = P[_IXX], P[_IYY], P[_IZZ], P[_IXZ]
    Hwx = Ixx * p - Ixz * r
    Hwy = Iyy * q
    Hwz = Izz * r - Ixz * p
    gyr = _cross(p, q, r, Hwx, Hwy, Hwz)
    rhs[0] = FEx - Mf * wvx
    rhs[1] = FEy - Mf * wvy
    rhs[2] = FEz - Mf * wvz
    rhs[3] = mt[0] - gyr[0]
    rhs[4] = mt[1] - gyr[1]
    rhs[5] = mt[2] - gyr[2]
    return Tt, CTt, mu2t, lamt


@njit(cache=True, error_model="numpy")
def _add_body_mass(A6, rmx, rmy, rmz, Sxx, Syy, Szz, Sxy, Sxz, Syz):
    """Add a body's first moment ``rm = int m rho`` and second moments ``S = int m rho rho^T``
    (about the c.g.) to A6: ``-[rm]x`` upper right, ``[rm]x`` lower left and the inertia
    ``J = tr(S) I - S``."""
    A6[3, 1] += -rmz
    A6[3, 2] += rmy
    A6[4, 0] += rmz
    A6[4, 2] += -rmx
    A6[5, 0] += -rmy
    A6[5, 1] += rmx
    A6[1, 3] += -rmz
    A6[2, 3] += rmy
    A6[0, 4] += rmz
    A6[2, 4] += -rmx
    A6[0, 5] += -rmy
    A6[1, 5] += rmx
    tr = Sxx + Syy + Szz
    A6[3, 3] += tr - Sxx
    A6[4, 4] += tr - Syy
    A6[5, 5] += tr - Szz
    A6[3, 4] -= Sxy
    A6[4, 3] -= Sxy
    A6[3, 5] -= Sxz
    A6[5, 3] -= Sxz
    A6[4, 5] -= Syz
    A6[5, 4] -= Syz


@njit(cache=True, error_model="numpy")
def _wake_harmonics(harm, cw, sw, hs):
    """Prescribed higher-harmonic inflow amplitude at wake azimuth (cos, sin) = (cw, sw):
    ``hs sum_h [c_h cos h psi_w + s_h sin h psi_w]``, harmonics by repeated complex
    multiplication (no trig per blade)."""
    lh = 0.0
    if hs != 0.0:
        zr, zi = 1.0, 0.0
        hcur = 0
        for k in range(harm.shape[0]):
            hk = int(harm[k, 0])
            if hk < hcur:
                zr, zi, hcur = 1.0, 0.0, 0
            while hcur < hk:
                zr, zi = zr * cw - zi * sw, zr * sw + zi * cw
                hcur += 1
            lh += harm[k, 1] * zr + harm[k, 2] * zi
        lh *= hs
    return lh


@njit(cache=True, error_model="numpy")
def _inflow(P, dy, aux, N, u, v, w, p, q, r, l0, ls, lc, ltr, CT, Fs, Fc, Qrot, Tt, CTt,
            mu2t, lamt):
    """Pitt-Peters inflow with wake skew (hub frame, no sideslip orientation), the tail-rotor
    inflow, and the rotor diagnostics aux[6:9], aux[15:18]."""
    R, Om = P[_R], P[_OM]
    OR = Om * R
    ks = P[_RHO] * math.pi * R * R * OR * OR
    CT /= ks
    Fs /= ks
    Fc /= ks
    wh = _cross(p, q, r, P[_HX], P[_HY], P[_HZ])
    Vhx, Vhy, Vhz = u + wh[0], v + wh[1], w + wh[2]
    mu = math.sqrt(Vhx * Vhx + Vhy * Vhy) / OR
    lamt_m = l0 - Vhz / OR
    vT = math.sqrt(mu * mu + lamt_m * lamt_m)
    if vT < 1e-4:
        vT = 1e-4
    vm = (mu * mu + lamt_m * (lamt_m + l0)) / vT
    if vm < 1e-4:
        vm = 1e-4
    if P[_DYN] != 0.0:
        chi = math.atan2(mu, abs(lamt_m))
        X = math.tan(0.5 * chi)
        cc = math.cos(chi)
        # lambda = Lm F, Lm = [[1/(2 vT), 0, -k X/vm], [0, 4/(vm (1+cc)), 0],
        #                      [k X/vT, 0, 4 cc/(vm (1+cc))]], k = 15 pi/64
        kk = 15.0 * math.pi / 64.0
        a11 = 0.5 / vT
        a13 = -kk * X / vm
        a31 = kk * X / vT
        a33 = 4.0 * cc / (vm * (1.0 + cc))
        a22 = 4.0 / (vm * (1.0 + cc))
        det = a11 * a33 - a13 * a31
        i11, i13, i31, i33 = a33 / det, -a13 / det, -a31 / det, a11 / det
        dy[9 + 2 * N] = Om / _M0 * (CT - (i11 * l0 + i13 * lc))
        dy[10 + 2 * N] = Om / _M1 * (Fs - ls / a22)
        dy[11 + 2 * N] = Om / _M1 * (Fc - (i31 * l0 + i33 * lc))
    else:
        dy[9 + 2 * N] = 0.0
        dy[10 + 2 * N] = 0.0
        dy[11 + 2 * N] = 0.0
    vTt = math.sqrt(mu2t + lamt * lamt)
    if vTt < 1e-4:
        vTt = 1e-4
    dy[12 + 2 * N] = P[_TRO] / _M0 * (CTt - 2.0 * ltr * vTt)
    aux[6] = CT
    aux[7] = Qrot
    aux[8] = Tt
    aux[15] = lamt_m
    aux[16] = Fs
    aux[17] = Fc
