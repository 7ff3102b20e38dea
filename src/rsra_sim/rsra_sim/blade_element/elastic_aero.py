"""Numba kernel terms of the elastic blade's aerodynamics (for :mod:`.elastic`).

The strip theory of :mod:`.dynamics` at the deflected section: the segment's modal deflection
and slopes, its velocity (modal rates included), the section turned by the local slopes
(``n - w' b``, ``e_T + v' b``), and the generalised aerodynamic forces ``f . J_d`` projected
on the blade's DOFs.
"""
from __future__ import annotations

import math

from numba import njit

from .airfoil import airfoil
from .dynamics import _cross
from .packing import _A, _ABL, _AST, _C, _CD0, _CD1, _CD2, _E, _NQP, _OM, _R, _RHO, _TW, NP

__all__ = ["elastic_aero"]


@njit(cache=True, error_model="numpy")
def _segment_deflection(P, base, nf, nz, qv, E):
    """Deflections, their rates and slopes at an aerodynamic segment:
    (w, w_t, w', v, v_t, v')."""
    w, wd, ws, v, vd, vs = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for k in range(nf):
        ph, dph = P[base + k], P[base + nf + k]
        w += ph * qv[k]
        wd += ph * qv[E + k]
        ws += dph * qv[k]
    for j in range(nz):
        ps, dps = P[base + 2 * nf + j], P[base + 2 * nf + nz + j]
        v += ps * qv[nf + j]
        vd += ps * qv[E + nf + j]
        vs += dps * qv[nf + j]
    return w, wd, ws, v, vd, vs


@njit(cache=True, error_model="numpy")
def elastic_aero(P, seg, vel, infl, lh, th_i, fr, qv, E, nf, nz, dz, lag, FM, QC, rotor):
    """Aerodynamic loads of the elastic blade (strip theory at the deflected, turned
    sections): force and moment about the c.g. added to FM, generalised forces ``f . J_d``
    to QC[:, 0]; returns the rotor's running (Qrot, CT, Fs, Fc) with this blade added."""
    (cb, sb, eRx, eRy, eTx, eTy, Ob, bd, Hx, Hy, Hz, vHx, vHy, aHx, aHy) = fr
    u, v_, w_, p, q, r = vel
    l0, ls, lc, sw, cw = infl
    Qrot, CT, Fs, Fc = rotor
    R, e = P[_R], P[_E]
    OR = P[_OM] * R
    bx, by, bz = cb * eRx, cb * eRy, -sb
    nx, ny, nz_ = -sb * eRx, -sb * eRy, -cb
    lx, ly = -eTx, -eTy
    sg0 = NP + int(P[_NQP]) * (2 + E + nf * nf + nz * nz)
    for j in range(seg.shape[1]):
        rr = seg[0, j]
        s = rr * R - e
        w, wd, ws, v, vd, vs = _segment_deflection(P, sg0 + j * 2 * E, nf, nz, qv, E)
        rx, ry, rz = Hx + s * bx + w * nx + v * lx, Hy + s * by + w * ny + v * ly, \
            Hz + s * bz + w * nz_
        # point velocity relative to the body: s b' + w_t n + w n' + v_t l + v l'
        Vx = vHx + s * (bd * nx + Ob * cb * eTx) + wd * nx + w * (-bd * bx - Ob * sb * eTx) \
            + vd * lx + v * Ob * eRx
        Vy = vHy + s * (bd * ny + Ob * cb * eTy) + wd * ny + w * (-bd * by - Ob * sb * eTy) \
            + vd * ly + v * Ob * eRy
        Vz = s * bd * nz_ + wd * nz_ - w * bd * bz
        wr = _cross(p, q, r, rx, ry, rz)
        lam = l0 + rr * (ls * sw + lc * cw) + lh * seg[2, j]
        Vx += u + wr[0]
        Vy += v_ + wr[1]
        Vz += w_ + wr[2] - lam * OR
        # the section turned by the slopes: normal n - w' b, chord (motion) e_T + v' b
        Nx, Ny, Nz = nx - ws * bx, ny - ws * by, nz_ - ws * bz
        Tx, Ty, Tz = eTx + vs * bx, eTy + vs * by, vs * bz
        UT = Vx * Tx + Vy * Ty + Vz * Tz
        UP = Vx * Nx + Vy * Ny + Vz * Nz
        U = math.sqrt(UT * UT + UP * UP)
        cl, cd = airfoil(th_i + P[_TW] * rr - math.atan2(UP, UT), P[_A], P[_AST], P[_ABL],
                         P[_CD0], P[_CD1], P[_CD2])
        qd = 0.5 * P[_RHO] * P[_C] * U * seg[1, j] * R
        Fn = qd * (cl * UT - cd * UP)
        Fxp = qd * (cl * UP + cd * UT)
        fx, fy, fz = Fn * Nx - Fxp * Tx, Fn * Ny - Fxp * Ty, Fn * Nz - Fxp * Tz
        _aero_project(FM, QC, rx, ry, rz, fx, fy, fz, s, w, v, cb, sb, bx, by, bz, nx, ny,
                      nz_, lx, ly, eRx, eRy, P, sg0 + j * 2 * E, nf, E, dz, lag)
        Qrot += (e + s * cb) * Fxp
        dT = -fz                          # along k (thrust, up)
        CT += dT
        Fs += dT * rr * sw
        Fc += dT * rr * cw
    return Qrot, CT, Fs, Fc


@njit(cache=True, error_model="numpy")
def _aero_project(FM, QC, rx, ry, rz, fx, fy, fz, s, w, v, cb, sb, bx, by, bz, nx, ny, nz_,
                  lx, ly, eRx, eRy, P, base, nf, E, dz, lag):
    """A segment force f at rho: its load about the c.g. and its generalised forces
    ``f . J_d`` (the DOF directions at the segment, foreshortening neglected: second order
    in the aerodynamic terms)."""
    FM[0] += fx
    FM[1] += fy
    FM[2] += fz
    m_ = _cross(rx, ry, rz, fx, fy, fz)
    FM[3] += m_[0]
    FM[4] += m_[1]
    FM[5] += m_[2]
    fn = fx * nx + fy * ny + fz * nz_
    fb = fx * bx + fy * by + fz * bz
    fl = fx * lx + fy * ly
    QC[0, 0] += s * fn - w * fb
    if lag:
        QC[1, 0] += (s * cb - w * sb) * fl - v * (fx * eRx + fy * eRy)
    for c in range(E):
        if c < nf:
            QC[dz + c, 0] += P[base + c] * fn
        else:
            QC[dz + c, 0] += P[base + nf + c] * fl
