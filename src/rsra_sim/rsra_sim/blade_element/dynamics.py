"""Numba kernel of the blade-element plant: the state derivative (the physics).

Frames and conventions (see PHYSICS_BLADE_ELEMENT.md)
-----------------------------------------------------
Body axes x forward, y right, z down, origin at the fuselage c.g. The rotor turns
counter-clockwise seen from above (angular velocity ``Omega k``, ``k = -z``). Blade i is at
azimuth ``psi_i = psi_1 + 2 pi (i-1)/N`` measured from the NOSE in the direction of rotation
(``psi = 90 deg`` over the left side): with it the multiblade coordinates have the signs of
the paper's model (beta_1c > 0 tilts the disc back, beta_1s > 0 to the right). The inflow
(Pitt-Peters, prescribed wake harmonics) uses the tail azimuth ``psi_w = psi + pi``.

Blade i: rigid, uniform mass from the flap hinge (offset e) to the tip, flap angle beta_i up.
Element at distance s from the hinge: ``rho = H + s b`` with ``H = hub + e e_r``,
``b = cos(beta) e_r + sin(beta) k``, normal ``n = -sin(beta) e_r + cos(beta) k``. Its absolute
acceleration is written exactly (body frame rotating with omega, origin accelerating):

    a = V' + omega x V + omega' x rho + omega x (omega x rho) + 2 omega x rho'_rel + rho''_rel

Newton-Euler for every blade (hinge force = integral of aero + gravity - m a, moment about
the c.g. likewise) and for the fuselage gives a linear system in (V', omega', beta_i''), symmetric,
solved by eliminating the blades (Schur complement, 6 x 6). No force is injected: the
fuselage sees only what the blades transmit at their hinges, the tail rotor, gravity and drag.

State, controls and the packed parameters: :mod:`.packing`.
"""
from __future__ import annotations

import math

from numba import njit

from .airfoil import airfoil
from .packing import (_A, _ABL, _AST, _C, _CB, _CD0, _CD1, _CD2, _CZ, _DPH, _E, _G, _HS, _HX, _HY, _HZ, _IB, _IXX, _IXZ, _IYY, _IZZ, _KB, _KZ, _LAG,
                      _MB, _MF, _MODE, _MZMAX, _N, _OM, _PSI0, _R, _RHO, _SB, _TW, MODE_FREE, MODE_PRESCRIBED, W_FIXED,
                      W_PER_BLADE)

from .terms import _M0, _M1, _cross, _fuselage_loads, _inflow  # noqa: F401  (_M0, _M1, _cross: kernels import them here)

__all__ = ["derivative", "airfoil"]   # airfoil re-exported from .airfoil



@njit(cache=True, error_model="numpy")
def _solve6(A, b):
    """Gaussian elimination with partial pivoting, A (6, 6) and b (6,) overwritten; b = x."""
    n = 6
    for c in range(n):
        piv = c
        big = abs(A[c, c])
        for rr in range(c + 1, n):
            if abs(A[rr, c]) > big:
                big = abs(A[rr, c])
                piv = rr
        if piv != c:
            for k in range(n):
                tmp = A[c, k]
                A[c, k] = A[piv, k]
                A[piv, k] = tmp
            tmp = b[c]
            b[c] = b[piv]
            b[piv] = tmp
        inv = 1.0 / A[c, c]
        for rr in range(c + 1, n):
            f = A[rr, c] * inv
            if f != 0.0:
                for k in range(c, n):
                    A[rr, k] -= f * A[c, k]
                b[rr] -= f * b[c]
    for c in range(n - 1, -1, -1):
        s = b[c]
        for k in range(c + 1, n):
            s -= A[c, k] * b[k]
        b[c] = s / A[c, c]


@njit(cache=True, error_model="numpy")
def derivative(t, y, uc, P, seg, harm, bdd_in, dy, aux, W):
    """dy = f(t, y, uc); aux (NAUX,) diagnostics; W scratch of ``packing.scratch_size(N)``.

    P[_MODE]: 0 free flight; 1 fuselage held (V' = omega' = 0, fuselage rows of dy are 0, aux
    res_* = the fuselage-equation imbalance, used by trim); 2 as 1 with the flap accelerations
    prescribed by ``bdd_in`` (hub-load tests).

    One function on purpose: its physical terms are the sections marked ``# ---- [name]``
    (blade frame, inertial, aerodynamic, hinge, mass coupling, fuselage, elimination, hub
    loads, kinematics, inflow). Split into numba functions (docs/notes/flexible.md, section
    5) the same terms ran 10 % slower per call and changed the last bits of the result
    (fastmath reassociates across the new boundaries, 1e-13 relative): the rigid plant must
    stay identical to the bit, so the split is kept only where nothing depends on the bits,
    the elastic blade (:mod:`.elastic`).
    """
    N = int(P[_N])
    R = P[_R]
    e = P[_E]
    Om = P[_OM]
    rho = P[_RHO]
    g = P[_G]
    mb, Sb, Ib = P[_MB], P[_SB], P[_IB]
    mode = P[_MODE]
    nseg = seg.shape[1]
    nh = harm.shape[0]
    u, v, w = y[0], y[1], y[2]
    p, q, r = y[3], y[4], y[5]
    ph, th = y[6], y[7]
    ib = 9
    l0, ls, lc = y[9 + 2 * N], y[10 + 2 * N], y[11 + 2 * N]
    ltr = y[12 + 2 * N]
    B1s, thC, A1s, thTR = uc[0], uc[1], uc[2], uc[3]
    sph, cph = math.sin(ph), math.cos(ph)
    sth, cth = math.sin(th), math.cos(th)
    gx, gy, gz = -g * sth, g * sph * cth, g * cph * cth
    OR = Om * R
    # omega x V (part of the c.g. acceleration)
    wvx, wvy, wvz = _cross(p, q, r, u, v, w)
    # mass-matrix accumulators (W scratch): A6 (36), rhs (6), per blade c_i (6N), Q_i (N)
    # the layout of packing.W_FIXED / W_PER_BLADE; numba does not check bounds: refuse short W
    if W.shape[0] < W_FIXED + W_PER_BLADE * N:
        raise ValueError("scratch W shorter than packing.scratch_size(N)")
    A6 = W[0:36].reshape(6, 6)
    rhs = W[36:42]
    zb = W[42:48]                                  # fuselage accelerations
    o = W_FIXED
    cvec = W[o:o + 12 * N].reshape(2 * N, 6)       # flap DOFs, then lag DOFs
    Qf = W[o + 12 * N:o + 14 * N]
    gm = W[o + 14 * N:o + 16 * N]                  # generalised masses
    Fk = W[o + 16 * N:o + 19 * N].reshape(N, 3)
    Mk = W[o + 19 * N:o + 22 * N].reshape(N, 3)
    lag = P[_LAG] != 0.0
    nd = 2 * N if lag else N
    if y.shape[0] < 13 + 2 * nd or dy.shape[0] < 13 + 2 * nd:
        raise ValueError("y or dy shorter than packing.n_state(N, lag)")
    iz = 13 + 2 * N                                # lag states (when enabled)
    for i in range(6):
        rhs[i] = 0.0
        for j in range(6):
            A6[i, j] = 0.0
    Mtot = P[_MF] + N * mb
    A6[0, 0] = Mtot
    A6[1, 1] = Mtot
    A6[2, 2] = Mtot
    A6[3, 3] = P[_IXX]
    A6[4, 4] = P[_IYY]
    A6[5, 5] = P[_IZZ]
    A6[3, 5] = -P[_IXZ]
    A6[5, 3] = -P[_IXZ]
    psi1 = P[_PSI0] + Om * t
    CT = 0.0
    Qrot = 0.0
    Fs = 0.0
    Fc = 0.0
    hx, hy, hz = P[_HX], P[_HY], P[_HZ]
    a_l, a_st, a_bl = P[_A], P[_AST], P[_ABL]
    cd0, cd1, cd2 = P[_CD0], P[_CD1], P[_CD2]
    chord = P[_C]
    tw = P[_TW]
    cdp, sdp = math.cos(P[_DPH]), math.sin(P[_DPH])
    hs = P[_HS]
    for i in range(N):
        # ---- [blade frame] azimuth, flap, lag, hinge position / velocity / acceleration ----
        psi = psi1 + 2.0 * math.pi * i / N
        cps, sps = math.cos(psi), math.sin(psi)
        erx, ery = cps, -sps            # e_r (z = 0)
        etx, ety = -sps, -cps           # e_t, direction of motion
        be = y[ib + i]
        bd = y[ib + N + i]
        cb, sb = math.cos(be), math.sin(be)
        # hinge at the true azimuth; the blade at psi - zeta (lag back), turning at Ob
        Hx, Hy, Hz = hx + e * erx, hy + e * ery, hz
        vHx, vHy, vHz = e * Om * etx, e * Om * ety, 0.0
        aHx, aHy = -e * Om * Om * erx, -e * Om * Om * ery
        if lag:
            ze, zd = y[iz + i], y[iz + N + i]
            cz, sz = math.cos(ze), math.sin(ze)
            eRx, eRy = cz * erx - sz * etx, cz * ery - sz * ety
            eTx, eTy = sz * erx + cz * etx, sz * ery + cz * ety
            Ob = Om - zd
        else:
            ze, zd = 0.0, 0.0
            eRx, eRy, eTx, eTy = erx, ery, etx, ety
            Ob = Om
        # b = cb e_R + sb k, n = -sb e_R + cb k, k = (0, 0, -1); lag direction l = -cb e_T
        bx, by, bz = cb * eRx, cb * eRy, -sb
        nx, ny, nz = -sb * eRx, -sb * eRy, -cb
        bdx = bd * nx + Ob * cb * eTx
        bdy = bd * ny + Ob * cb * eTy
        bdz = bd * nz
        # rho''_rel without the beta'', zeta'' terms: a_H + s * bdd
        bddx = -bd * bd * bx - 2.0 * sb * Ob * bd * eTx - Ob * Ob * cb * eRx
        bddy = -bd * bd * by - 2.0 * sb * Ob * bd * eTy - Ob * Ob * cb * eRy
        bddz = -bd * bd * bz
        # ---- [inertial] known acceleration a_k = ak0 + s ak1 (gravity moved in: f - m a with a - g)
        t1 = _cross(p, q, r, Hx, Hy, Hz)
        t2 = _cross(p, q, r, t1[0], t1[1], t1[2])
        t3 = _cross(p, q, r, vHx, vHy, vHz)
        ak0x = wvx + t2[0] + 2.0 * t3[0] + aHx - gx
        ak0y = wvy + t2[1] + 2.0 * t3[1] + aHy - gy
        ak0z = wvz + t2[2] + 2.0 * t3[2] - gz
        t1 = _cross(p, q, r, bx, by, bz)
        t2 = _cross(p, q, r, t1[0], t1[1], t1[2])
        t3 = _cross(p, q, r, bdx, bdy, bdz)
        ak1x = t2[0] + 2.0 * t3[0] + bddx
        ak1y = t2[1] + 2.0 * t3[1] + bddy
        ak1z = t2[2] + 2.0 * t3[2] + bddz
        # inertial + gravity loads (closed-form integrals over the uniform blade)
        Fx = -(mb * ak0x + Sb * ak1x)
        Fy = -(mb * ak0y + Sb * ak1y)
        Fz = -(mb * ak0z + Sb * ak1z)
        c1 = _cross(Hx, Hy, Hz, ak0x, ak0y, ak0z)
        c2 = _cross(Hx, Hy, Hz, ak1x, ak1y, ak1z)
        c3 = _cross(bx, by, bz, ak0x, ak0y, ak0z)
        c4 = _cross(bx, by, bz, ak1x, ak1y, ak1z)
        Mx = -(mb * c1[0] + Sb * (c2[0] + c3[0]) + Ib * c4[0])
        My = -(mb * c1[1] + Sb * (c2[1] + c3[1]) + Ib * c4[1])
        Mz = -(mb * c1[2] + Sb * (c2[2] + c3[2]) + Ib * c4[2])
        flap = -(Sb * (ak0x * nx + ak0y * ny + ak0z * nz) + Ib * (ak1x * nx + ak1y * ny + ak1z * nz))
        lx, ly = -cb * eTx, -cb * eTy
        lagm = -(Sb * (ak0x * lx + ak0y * ly) + Ib * (ak1x * lx + ak1y * ly))
        # ---- [aerodynamic] strip theory on the radial segments ----
        # pitch: cos(psi - d), sin(psi - d) by angle addition (no trig per blade)
        th_i = thC + A1s * (cps * cdp + sps * sdp) + B1s * (sps * cdp - cps * sdp)
        sw, cw = -sps, -cps                  # wake azimuth psi + pi
        lh = 0.0
        if hs != 0.0:
            # harmonics of the wake azimuth by repeated complex multiplication
            zr, zi = 1.0, 0.0
            hcur = 0
            for k in range(nh):
                hk = int(harm[k, 0])
                if hk < hcur:
                    zr, zi, hcur = 1.0, 0.0, 0
                while hcur < hk:
                    zr, zi = zr * cw - zi * sw, zr * sw + zi * cw
                    hcur += 1
                lh += harm[k, 1] * zr + harm[k, 2] * zi
            lh *= hs
        Fax, Fay, Faz = 0.0, 0.0, 0.0
        Msx, Msy, Msz = 0.0, 0.0, 0.0
        flap_a = 0.0
        lag_a = 0.0
        for j in range(nseg):
            rr = seg[0, j]
            ds = seg[1, j] * R
            s = rr * R - e
            rhx, rhy, rhz = Hx + s * bx, Hy + s * by, Hz + s * bz
            wr = _cross(p, q, r, rhx, rhy, rhz)
            lam = l0 + rr * (ls * sw + lc * cw) + lh * seg[2, j]
            Vx = u + wr[0] + vHx + s * bdx
            Vy = v + wr[1] + vHy + s * bdy
            Vz = w + wr[2] + vHz + s * bdz - lam * OR
            UT = Vx * eTx + Vy * eTy
            UP = Vx * nx + Vy * ny + Vz * nz
            U2 = UT * UT + UP * UP
            U = math.sqrt(U2)
            alpha = th_i + tw * rr - math.atan2(UP, UT)
            cl, cd = airfoil(alpha, a_l, a_st, a_bl, cd0, cd1, cd2)
            qd = 0.5 * rho * chord * U * ds
            # F_n = q (cl cos phi - cd sin phi), F_x = q (cl sin phi + cd cos phi), U cos phi = UT
            Fn = qd * (cl * UT - cd * UP)
            Fxp = qd * (cl * UP + cd * UT)
            fx = Fn * nx - Fxp * eTx
            fy = Fn * ny - Fxp * eTy
            fz = Fn * nz
            Fax += fx
            Fay += fy
            Faz += fz
            Msx += s * fx
            Msy += s * fy
            Msz += s * fz
            flap_a += s * Fn
            lag_a += s * cb * Fxp
            Qrot += (e + s * cb) * Fxp
            dT = Fn * cb                      # along k (thrust, up)
            CT += dT
            Fs += dT * rr * sw
            Fc += dT * rr * cw
        c1 = _cross(Hx, Hy, Hz, Fax, Fay, Faz)
        c2 = _cross(bx, by, bz, Msx, Msy, Msz)
        Fk[i, 0] = Fx + Fax
        Fk[i, 1] = Fy + Fay
        Fk[i, 2] = Fz + Faz
        Mk[i, 0] = Mx + c1[0] + c2[0]
        Mk[i, 1] = My + c1[1] + c2[1]
        Mk[i, 2] = Mz + c1[2] + c2[2]
        # ---- [hinge] spring and damper moments in the generalised forces ----
        Qf[i] = flap + flap_a - P[_KB] * be - P[_CB] * bd
        gm[i] = Ib
        if lag:
            # hydraulic lag damper: linear, its moment held at the blow-off limit (if any)
            mz = P[_CZ] * zd
            mzl = P[_MZMAX]
            if mzl > 0.0 and abs(mz) > mzl:
                mz = mzl if mz > 0.0 else -mzl
            Qf[N + i] = lagm + lag_a - P[_KZ] * ze - mz
            gm[N + i] = Ib * cb * cb
            hl = _cross(Hx, Hy, Hz, lx, ly, 0.0)
            bl = _cross(bx, by, bz, lx, ly, 0.0)
            cl_ = cvec[N + i]
            cl_[0], cl_[1], cl_[2] = Sb * lx, Sb * ly, 0.0
            cl_[3] = Sb * hl[0] + Ib * bl[0]
            cl_[4] = Sb * hl[1] + Ib * bl[1]
            cl_[5] = Sb * hl[2] + Ib * bl[2]
        # The hinge moment (spring/damper) needs no term of its own: Mk is the blade's whole
        # moment about the c.g., whose hinge-axis part equals it once beta'' is solved.
        # ---- [mass coupling] vectors c_i = [S n; S H x n + I b x n] and the blade mass blocks
        hn = _cross(Hx, Hy, Hz, nx, ny, nz)
        bn = _cross(bx, by, bz, nx, ny, nz)
        cv = cvec[i]
        cv[0], cv[1], cv[2] = Sb * nx, Sb * ny, Sb * nz
        cv[3] = Sb * hn[0] + Ib * bn[0]
        cv[4] = Sb * hn[1] + Ib * bn[1]
        cv[5] = Sb * hn[2] + Ib * bn[2]
        rmx, rmy, rmz = mb * Hx + Sb * bx, mb * Hy + Sb * by, mb * Hz + Sb * bz
        # upper right -[rm]x, lower left [rm]x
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
        # J = int m (|rho|^2 I - rho rho^T)
        Sxx = mb * Hx * Hx + 2.0 * Sb * Hx * bx + Ib * bx * bx
        Syy = mb * Hy * Hy + 2.0 * Sb * Hy * by + Ib * by * by
        Szz = mb * Hz * Hz + 2.0 * Sb * Hz * bz + Ib * bz * bz
        Sxy = mb * Hx * Hy + Sb * (Hx * by + bx * Hy) + Ib * bx * by
        Sxz = mb * Hx * Hz + Sb * (Hx * bz + bx * Hz) + Ib * bx * bz
        Syz = mb * Hy * Hz + Sb * (Hy * bz + by * Hz) + Ib * by * bz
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
    # ---- [fuselage] external loads: gravity, drag, tail rotor; its inertia terms ----
    Tt, CTt, mu2t, lamt = _fuselage_loads(P, rhs, u, v, w, p, q, r, gx, gy, gz, wvx, wvy, wvz,
                                          ltr, thTR)
    FRx, FRy, FRz, MRx, MRy, MRz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    for i in range(N):
        FRx += Fk[i, 0]
        FRy += Fk[i, 1]
        FRz += Fk[i, 2]
        MRx += Mk[i, 0]
        MRy += Mk[i, 1]
        MRz += Mk[i, 2]
    rhs[0] += FRx
    rhs[1] += FRy
    rhs[2] += FRz
    rhs[3] += MRx
    rhs[4] += MRy
    rhs[5] += MRz
    # ---- [elimination] rows of the generalised accelerations in dy: flap, then lag ----
    if mode == MODE_FREE:
        for d in range(nd):
            cv = cvec[d]
            qi = Qf[d] / gm[d]
            for a in range(6):
                rhs[a] -= cv[a] * qi
                ca = cv[a] / gm[d]
                for b in range(6):
                    A6[a, b] -= ca * cv[b]
        _solve6(A6, rhs)
        for a in range(6):
            zb[a] = rhs[a]
        for d in range(nd):
            cv = cvec[d]
            s = Qf[d]
            for a in range(6):
                s -= cv[a] * zb[a]
            dy[ib + N + d if d < N else iz + N + (d - N)] = s / gm[d]
        for a in range(9, 15):
            aux[a] = 0.0
    else:
        for a in range(6):
            zb[a] = 0.0
        for d in range(nd):
            bddi = bdd_in[d] if mode == MODE_PRESCRIBED else Qf[d] / gm[d]
            dy[ib + N + d if d < N else iz + N + (d - N)] = bddi
            cv = cvec[d]
            for a in range(6):
                rhs[a] -= cv[a] * bddi
        for a in range(6):
            aux[9 + a] = rhs[a]
    # ---- [hub loads] of the blades (diagnostics, aux[0:6]): everything but the inertia of the
    # fuselage accelerations (exact when the fuselage is held, modes 1 and 2)
    aux[0], aux[1], aux[2] = FRx, FRy, FRz
    aux[3], aux[4], aux[5] = MRx, MRy, MRz
    for d in range(nd):
        cv = cvec[d]
        bddi = dy[ib + N + d if d < N else iz + N + (d - N)]
        aux[0] -= cv[0] * bddi
        aux[1] -= cv[1] * bddi
        aux[2] -= cv[2] * bddi
        aux[3] -= cv[3] * bddi
        aux[4] -= cv[4] * bddi
        aux[5] -= cv[5] * bddi
    # ---- [kinematics] fuselage attitude and blade angle rates ----
    dy[0], dy[1], dy[2] = zb[0], zb[1], zb[2]
    dy[3], dy[4], dy[5] = zb[3], zb[4], zb[5]
    if mode == MODE_FREE:
        tth = sth / cth
        dy[6] = p + (q * sph + r * cph) * tth
        dy[7] = q * cph - r * sph
        dy[8] = (q * sph + r * cph) / cth
    else:
        dy[6] = 0.0
        dy[7] = 0.0
        dy[8] = 0.0
    for i in range(N):
        dy[ib + i] = y[ib + N + i]
        if lag:
            dy[iz + i] = y[iz + N + i]
    # ---- [inflow] Pitt-Peters with wake skew, the tail-rotor inflow (terms._inflow) ----
    _inflow(P, dy, aux, N, u, v, w, p, q, r, l0, ls, lc, ltr, CT, Fs, Fc, Qrot, Tt, CTt,
            mu2t, lamt)
