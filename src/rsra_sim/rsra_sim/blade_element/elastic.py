"""Numba kernel of the blade-element plant with elastic blades (modal superposition).

Blade i keeps the rigid flap and lag hinge rotations of :mod:`.dynamics` (beta, zeta) and adds
E = n_flap + n_lag elastic modes (:mod:`.modal`: the rotating modes of the plant's blade). A
blade point at distance s from the hinge is at

    rho = H + (s + u) b + w n + v l,   w = sum_k phi_k(s) q_k,  v = sum_j psi_j(s) r_j,
    u = -1/2 integral_0^s (w'^2 + v'^2)   (radial foreshortening of the bending),

b, n the blade axis and normal of :mod:`.dynamics`, ``l = -e_T`` the lag-back direction. Its
absolute acceleration is written exactly, as for the rigid blade (body frame rotating with
omega, origin accelerating); the loads are integrated over :data:`.modal.N_POINTS` structural
points. The equations of every blade DOF x_d are the projections of ``f - m a`` on the
point's direction ``J_d = d rho / d x_d`` (d'Alembert), minus the modal bending stiffness
``Phi^T K_EI Phi`` and structural damping; the centrifugal stiffening is not added: it is the
centrifugal force of the kinematics working on the foreshortening u (so it follows the actual
rotor speed), and the flap-lag Coriolis coupling is the Coriolis force of the same
kinematics. The blade's DOFs are coupled among themselves (a mass matrix per blade, solved by
Cholesky) and to the fuselage (the Schur complement of :mod:`.dynamics`).

Aerodynamics: the strip theory of :mod:`.dynamics` at the deflected point, with its velocity
(modal rates included) and the section turned by the local slopes (``n - w' b``,
``e_T + v' b``); the generalised aerodynamic forces are ``f . J_d``. Hub loads (aux[0:6]), the
fuselage, tail rotor and inflow are those of :mod:`.dynamics`. MODE_PRESCRIBED is refused.

Every function here (and in :mod:`.elastic_aero`, the aerodynamic terms) is one physical
term (see each docstring); the split costs nothing that
matters here: this path has no older bits to keep.
"""
from __future__ import annotations

import math

from numba import njit

from .dynamics import _cross, _solve6
from .elastic_aero import elastic_aero
from .packing import (_CB, _CZ, _DPH, _E, _G, _HS, _HX, _HY,
                      _HZ, _IXX, _IXZ, _IYY, _IZZ, _KB, _KZ, _LAG, _MB, _MF, _MODE, _MZMAX, _N,
                      _NEF, _NEZ, _NQP, _OM, _PSI0, MODE_FREE, MODE_PRESCRIBED,
                      NP, W_FIXED)
from .terms import _add_body_mass, _fuselage_loads, _inflow, _wake_harmonics

__all__ = ["derivative_elastic"]


@njit(cache=True, error_model="numpy")
def _cholesky_solve(M, X, nb, ncol):
    """M (nb, nb) symmetric positive definite, overwritten by its Cholesky factor; X (nb, ncol)
    overwritten by ``M^-1 X``."""
    for j in range(nb):
        s = M[j, j]
        for k in range(j):
            s -= M[j, k] * M[j, k]
        d = math.sqrt(s)
        M[j, j] = d
        for i in range(j + 1, nb):
            s = M[i, j]
            for k in range(j):
                s -= M[i, k] * M[j, k]
            M[i, j] = s / d
    for c in range(ncol):
        for i in range(nb):
            s = X[i, c]
            for k in range(i):
                s -= M[i, k] * X[k, c]
            X[i, c] = s / M[i, i]
        for i in range(nb - 1, -1, -1):
            s = X[i, c]
            for k in range(i + 1, nb):
                s -= M[k, i] * X[k, c]
            X[i, c] = s / M[i, i]


@njit(cache=True, error_model="numpy")
def _point_deflection(P, base, nf, nz, qv, E):
    """Elastic deflection at a structural point: (s, m ds, w, w_t, v, v_t, u, u_t, u_tt known
    part); the foreshortening gradients ``dG q`` into qv[2E:3E]. qv = (q (E), q_t (E), .)."""
    s, mw = P[base], P[base + 1]
    w, wd, v, vd = 0.0, 0.0, 0.0, 0.0
    for k in range(nf):
        ph = P[base + 2 + k]
        w += ph * qv[k]
        wd += ph * qv[E + k]
    for j in range(nz):
        ps = P[base + 2 + nf + j]
        v += ps * qv[nf + j]
        vd += ps * qv[E + nf + j]
    u, ud, udd = 0.0, 0.0, 0.0
    gb = base + 2 + E
    for blk in range(2):
        n0 = 0 if blk == 0 else nf
        nn = nf if blk == 0 else nz
        for k in range(nn):
            gq, gqd = 0.0, 0.0
            for m in range(nn):
                G = P[gb + k * nn + m]
                gq += G * qv[n0 + m]
                gqd += G * qv[E + n0 + m]
            qv[2 * E + n0 + k] = gq
            u -= 0.5 * qv[n0 + k] * gq
            ud -= qv[n0 + k] * gqd
            udd -= qv[E + n0 + k] * gqd
        gb += nf * nf
    return s, mw, w, wd, v, vd, u, ud, udd


@njit(cache=True, error_model="numpy")
def _point_motion(fr, om, wv, gv, dfl, Jd, P, base, nf, nz, qv, E, dz, lag):
    """Position rho and known absolute acceleration a - g (all but V', omega' and the blade
    DOFs' second derivatives) of a structural point; its DOF directions ``J_d`` into Jd."""
    (cb, sb, eRx, eRy, eTx, eTy, Ob, bd, Hx, Hy, Hz, vHx, vHy, aHx, aHy) = fr
    p, q, r = om
    s, mw, w, wd, v, vd, u, ud, udd = dfl
    se = s + u
    bx, by, bz = cb * eRx, cb * eRy, -sb
    nx, ny, nz_ = -sb * eRx, -sb * eRy, -cb
    lx, ly = -eTx, -eTy
    # first derivatives of the frame (body axes): b', n', l'
    b1x, b1y, b1z = bd * nx + Ob * cb * eTx, bd * ny + Ob * cb * eTy, bd * nz_
    n1x, n1y, n1z = -bd * bx - Ob * sb * eTx, -bd * by - Ob * sb * eTy, -bd * bz
    l1x, l1y = Ob * eRx, Ob * eRy
    # known second derivatives (no beta'', zeta''): b'', n'', l''
    O2 = Ob * Ob
    b2x = -bd * bd * bx - 2.0 * sb * Ob * bd * eTx - O2 * cb * eRx
    b2y = -bd * bd * by - 2.0 * sb * Ob * bd * eTy - O2 * cb * eRy
    b2z = -bd * bd * bz
    n2x = -bd * bd * nx - 2.0 * cb * Ob * bd * eTx + O2 * sb * eRx
    n2y = -bd * bd * ny - 2.0 * cb * Ob * bd * eTy + O2 * sb * eRy
    n2z = -bd * bd * nz_
    rx = Hx + se * bx + w * nx + v * lx
    ry = Hy + se * by + w * ny + v * ly
    rz = Hz + se * bz + w * nz_
    vx = vHx + se * b1x + ud * bx + wd * nx + w * n1x + vd * lx + v * l1x
    vy = vHy + se * b1y + ud * by + wd * ny + w * n1y + vd * ly + v * l1y
    vz = se * b1z + ud * bz + wd * nz_ + w * n1z
    ax = aHx + se * b2x + 2.0 * ud * b1x + udd * bx + w * n2x + 2.0 * wd * n1x + v * O2 * eTx \
        + 2.0 * vd * l1x
    ay = aHy + se * b2y + 2.0 * ud * b1y + udd * by + w * n2y + 2.0 * wd * n1y + v * O2 * eTy \
        + 2.0 * vd * l1y
    az = se * b2z + 2.0 * ud * b1z + udd * bz + w * n2z + 2.0 * wd * n1z
    t1 = _cross(p, q, r, rx, ry, rz)
    t2 = _cross(p, q, r, t1[0], t1[1], t1[2])
    t3 = _cross(p, q, r, vx, vy, vz)
    ax += wv[0] + t2[0] + 2.0 * t3[0] - gv[0]
    ay += wv[1] + t2[1] + 2.0 * t3[1] - gv[1]
    az += wv[2] + t2[2] + 2.0 * t3[2] - gv[2]
    # DOF directions: beta, zeta, flap modes, lag modes
    Jd[0, 0], Jd[0, 1], Jd[0, 2] = se * nx - w * bx, se * ny - w * by, se * nz_ - w * bz
    if lag:
        a_ = se * cb - w * sb
        Jd[1, 0], Jd[1, 1], Jd[1, 2] = a_ * lx - v * eRx, a_ * ly - v * eRy, 0.0
    for c in range(E):
        g = qv[2 * E + c]
        sh = P[base + 2 + c]
        if c < nf:
            Jd[dz + c, 0], Jd[dz + c, 1], Jd[dz + c, 2] = sh * nx - g * bx, sh * ny - g * by, \
                sh * nz_ - g * bz
        else:
            Jd[dz + c, 0], Jd[dz + c, 1], Jd[dz + c, 2] = sh * lx - g * bx, sh * ly - g * by, \
                -g * bz
    return rx, ry, rz, ax, ay, az


@njit(cache=True, error_model="numpy")
def _elastic_inertia(P, fr, om, wv, gv, qv, E, nf, nz, nb, dz, lag, Jd, FM, Mb, QC, rmS):
    """Inertial and gravity loads of the elastic blade by quadrature over its points:
    FM[0:6] the force and moment about the c.g. of ``-m (a - g)``, QC[:, 0] the generalised
    forces ``-sum m (a - g) . J_d``, QC[:, 1:7] the coupling ``[sum m J_d; sum m rho x J_d]``
    to (V', omega'), Mb the blade's mass matrix ``sum m J_d . J_e``, rmS the first moment
    (3) and second moments (xx, yy, zz, xy, xz, yz) of its mass about the c.g."""
    nq = int(P[_NQP])
    sp = 2 + E + nf * nf + nz * nz
    for k in range(9):
        rmS[k] = 0.0
    for k in range(6):
        FM[k] = 0.0
    for d in range(nb):
        for c in range(7):
            QC[d, c] = 0.0
        for c in range(nb):
            Mb[d, c] = 0.0
    for pt in range(nq):
        base = NP + pt * sp
        dfl = _point_deflection(P, base, nf, nz, qv, E)
        mw = dfl[1]
        rx, ry, rz, ax, ay, az = _point_motion(fr, om, wv, gv, dfl, Jd, P, base, nf, nz, qv,
                                               E, dz, lag)
        FM[0] -= mw * ax
        FM[1] -= mw * ay
        FM[2] -= mw * az
        m_ = _cross(rx, ry, rz, ax, ay, az)
        FM[3] -= mw * m_[0]
        FM[4] -= mw * m_[1]
        FM[5] -= mw * m_[2]
        rmS[0] += mw * rx
        rmS[1] += mw * ry
        rmS[2] += mw * rz
        rmS[3] += mw * rx * rx
        rmS[4] += mw * ry * ry
        rmS[5] += mw * rz * rz
        rmS[6] += mw * rx * ry
        rmS[7] += mw * rx * rz
        rmS[8] += mw * ry * rz
        for d in range(nb):
            jx, jy, jz = Jd[d, 0], Jd[d, 1], Jd[d, 2]
            QC[d, 0] -= mw * (ax * jx + ay * jy + az * jz)
            rj = _cross(rx, ry, rz, jx, jy, jz)
            QC[d, 1] += mw * jx
            QC[d, 2] += mw * jy
            QC[d, 3] += mw * jz
            QC[d, 4] += mw * rj[0]
            QC[d, 5] += mw * rj[1]
            QC[d, 6] += mw * rj[2]
            for c in range(d, nb):
                Mb[d, c] += mw * (jx * Jd[c, 0] + jy * Jd[c, 1] + jz * Jd[c, 2])
    for d in range(nb):
        for c in range(d + 1, nb):
            Mb[c, d] = Mb[d, c]


@njit(cache=True, error_model="numpy")
def _elastic_frame(y, i, N, lag, psi1, Om, e, hx, hy, hz):
    """Blade i's rigid frame (as :mod:`.dynamics`): (cps, sps, be, ze, zd, fr) with fr =
    (cos beta, sin beta, e_R (x, y), e_T (x, y), its turn rate, beta', hinge H (3), its
    velocity (x, y) and acceleration (x, y))."""
    psi = psi1 + 2.0 * math.pi * i / N
    cps, sps = math.cos(psi), math.sin(psi)
    erx, ery, etx, ety = cps, -sps, -sps, -cps
    be, bd = y[9 + i], y[9 + N + i]
    if lag:
        ze, zd = y[13 + 2 * N + i], y[13 + 3 * N + i]
        cz, sz = math.cos(ze), math.sin(ze)
        eRx, eRy = cz * erx - sz * etx, cz * ery - sz * ety
        eTx, eTy = sz * erx + cz * etx, sz * ery + cz * ety
    else:
        ze, zd = 0.0, 0.0
        eRx, eRy, eTx, eTy = erx, ery, etx, ety
    fr = (math.cos(be), math.sin(be), eRx, eRy, eTx, eTy, Om - zd, bd, hx + e * erx,
          hy + e * ery, hz, e * Om * etx, e * Om * ety, -e * Om * Om * erx, -e * Om * Om * ery)
    return cps, sps, be, ze, zd, fr


@njit(cache=True, error_model="numpy")
def _elastic_restoring(P, QC, lag, be, bd, ze, zd):
    """Hinge terms of the generalised forces: flap spring and damper, lag spring and
    hydraulic damper (its moment held at the blow-off limit, if any)."""
    QC[0, 0] += -P[_KB] * be - P[_CB] * bd
    if lag:
        mz = P[_CZ] * zd
        mzl = P[_MZMAX]
        if mzl > 0.0 and abs(mz) > mzl:
            mz = mzl if mz > 0.0 else -mzl
        QC[1, 0] += -P[_KZ] * ze - mz


@njit(cache=True, error_model="numpy")
def _modal_stiffness(P, QC, qv, E, dz, n_seg):
    """``- K q - C q_t`` (modal bending stiffness and structural damping) on the elastic
    generalised forces."""
    nf, nz = int(P[_NEF]), int(P[_NEZ])
    ko = NP + int(P[_NQP]) * (2 + E + nf * nf + nz * nz) + n_seg * 2 * E
    co = ko + E * E
    for c in range(E):
        f = 0.0
        for m in range(E):
            f -= P[ko + c * E + m] * qv[m] + P[co + c * E + m] * qv[E + m]
        QC[dz + c, 0] += f


@njit(cache=True, error_model="numpy")
def _elastic_eliminate(mode, N, nb, W, wo, bs, A6, rhs, zb, aux):
    """Blade accelerations by the Schur complement: per blade ``X = Mb^-1 [Q, C]``, the
    fuselage block ``A6 - sum C^T X_C`` and ``rhs - sum C^T X_Q`` solved for zb (free
    flight; zb = 0 and the imbalance in aux[9:15] with the fuselage held); the blade
    accelerations ``X_Q - X_C zb`` into the X blocks' column 0."""
    for i in range(N):
        o = wo + i * bs
        Mb = W[o + 6:o + 6 + nb * nb].reshape(nb, nb)
        QC = W[o + 6 + nb * nb:o + 6 + nb * nb + 7 * nb].reshape(nb, 7)
        X = W[o + 6 + nb * nb + 7 * nb:o + 6 + nb * nb + 14 * nb].reshape(nb, 7)
        for d in range(nb):
            for c in range(7):
                X[d, c] = QC[d, c]
        _cholesky_solve(Mb, X, nb, 7)
        if mode == MODE_FREE:
            for a in range(6):
                for d in range(nb):
                    rhs[a] -= QC[d, 1 + a] * X[d, 0]
                    for b in range(6):
                        A6[a, b] -= QC[d, 1 + a] * X[d, 1 + b]
    if mode == MODE_FREE:
        _solve6(A6, rhs)
        for a in range(6):
            zb[a] = rhs[a]
            aux[9 + a] = 0.0
    else:
        for a in range(6):
            zb[a] = 0.0
    for i in range(N):
        o = wo + i * bs
        QC = W[o + 6 + nb * nb:o + 6 + nb * nb + 7 * nb].reshape(nb, 7)
        X = W[o + 6 + nb * nb + 7 * nb:o + 6 + nb * nb + 14 * nb].reshape(nb, 7)
        for d in range(nb):
            for a in range(6):
                X[d, 0] -= X[d, 1 + a] * zb[a]
        if mode != MODE_FREE:
            for a in range(6):
                for d in range(nb):
                    rhs[a] -= QC[d, 1 + a] * X[d, 0]
    if mode != MODE_FREE:
        for a in range(6):
            aux[9 + a] = rhs[a]


@njit(cache=True, error_model="numpy")
def _elastic_rates(y, dy, aux, W, wo, bs, N, nb, dz, E, lag, FR):
    """Rows of dy of the blade DOFs (angle rates = the rate states, rate rates = the solved
    accelerations) and the hub loads aux[0:6] = FR minus the inertia of the solved blade
    accelerations (``- sum C x''``; exact with the fuselage held)."""
    ie = 13 + (4 if lag else 2) * N
    for a in range(6):
        aux[a] = FR[a]
    for i in range(N):
        o = wo + i * bs
        QC = W[o + 6 + nb * nb:o + 6 + nb * nb + 7 * nb].reshape(nb, 7)
        X = W[o + 6 + nb * nb + 7 * nb:o + 6 + nb * nb + 14 * nb].reshape(nb, 7)
        dy[9 + i] = y[9 + N + i]
        dy[9 + N + i] = X[0, 0]
        if lag:
            dy[13 + 2 * N + i] = y[13 + 3 * N + i]
            dy[13 + 3 * N + i] = X[1, 0]
        for c in range(E):
            dy[ie + c * N + i] = y[ie + E * N + c * N + i]
            dy[ie + E * N + c * N + i] = X[dz + c, 0]
        for d in range(nb):
            for a in range(6):
                aux[a] -= QC[d, 1 + a] * X[d, 0]


@njit(cache=True, error_model="numpy")
def _elastic_blade(P, seg, harm, y, uc, i, N, lag, E, nf, nz, nb, dz, W, o, psi1, vel, gv, wv,
                   rotor):
    """All the terms of blade i (inertial, aerodynamic, hinge, elastic) into its W block at
    o: loads FM (6), Mb, QC; its mass moments into the fuselage block; returns the rotor's
    running (Qrot, CT, Fs, Fc)."""
    ie = 13 + (4 if lag else 2) * N
    qv = W[W_FIXED:W_FIXED + 3 * E]
    Jd = W[W_FIXED + 3 * E:W_FIXED + 3 * E + 3 * nb].reshape(nb, 3)
    for c in range(E):
        qv[c] = y[ie + c * N + i]
        qv[E + c] = y[ie + E * N + c * N + i]
    cps, sps, be, ze, zd, fr = _elastic_frame(y, i, N, lag, psi1, P[_OM], P[_E], P[_HX],
                                              P[_HY], P[_HZ])
    FM = W[o:o + 6]
    Mb = W[o + 6:o + 6 + nb * nb].reshape(nb, nb)
    QC = W[o + 6 + nb * nb:o + 6 + nb * nb + 7 * nb].reshape(nb, 7)
    rmS = W[o + 6 + nb * nb + 7 * nb:o + 6 + nb * nb + 7 * nb + 9]   # in X, used before it
    _elastic_inertia(P, fr, (vel[3], vel[4], vel[5]), wv, gv, qv, E, nf, nz, nb, dz, lag, Jd,
                     FM, Mb, QC, rmS)
    _add_body_mass(W[0:36].reshape(6, 6), rmS[0], rmS[1], rmS[2], rmS[3], rmS[4], rmS[5],
                   rmS[6], rmS[7], rmS[8])
    cdp, sdp = math.cos(P[_DPH]), math.sin(P[_DPH])
    th_i = uc[1] + uc[2] * (cps * cdp + sps * sdp) + uc[0] * (sps * cdp - cps * sdp)
    sw, cw = -sps, -cps
    lh = _wake_harmonics(harm, cw, sw, P[_HS])
    infl = (y[9 + 2 * N], y[10 + 2 * N], y[11 + 2 * N], sw, cw)
    rotor = elastic_aero(P, seg, vel, infl, lh, th_i, fr, qv, E, nf, nz, dz, lag, FM, QC,
                          rotor)
    _elastic_restoring(P, QC, lag, be, fr[7], ze, zd)
    _modal_stiffness(P, QC, qv, E, dz, seg.shape[1])
    return rotor


@njit(cache=True, error_model="numpy")
def derivative_elastic(t, y, uc, P, seg, harm, bdd_in, dy, aux, W):
    """dy = f(t, y, uc) of the plant with elastic blades (same contract as
    :func:`.dynamics.derivative`; W of ``packing.scratch_size(N, E, lag)``).

    Raises
    ------
    ValueError
        For MODE_PRESCRIBED, or W, y or dy too short.
    """
    N = int(P[_N])
    nf, nz = int(P[_NEF]), int(P[_NEZ])
    E = nf + nz
    lag = P[_LAG] != 0.0
    dz = 2 if lag else 1
    nb = dz + E
    mode = P[_MODE]
    if mode == MODE_PRESCRIBED:
        raise ValueError("prescribed blade accelerations are not defined with elastic modes")
    bs = 6 + nb * nb + 14 * nb
    wo = W_FIXED + 3 * E + 3 * nb
    if W.shape[0] < wo + N * bs:
        raise ValueError("scratch W shorter than packing.scratch_size(N, E, lag)")
    ny = 13 + (4 if lag else 2) * N + 2 * E * N
    if y.shape[0] < ny or dy.shape[0] < ny:
        raise ValueError("y or dy shorter than packing.n_state(N, lag, E)")
    u, v, w, p, q, r = y[0], y[1], y[2], y[3], y[4], y[5]
    sph, cph = math.sin(y[6]), math.cos(y[6])
    sth, cth = math.sin(y[7]), math.cos(y[7])
    g = P[_G]
    gv = (-g * sth, g * sph * cth, g * cph * cth)
    wv = _cross(p, q, r, u, v, w)
    A6, rhs, zb = W[0:36].reshape(6, 6), W[36:42], W[42:48]
    for a in range(6):
        rhs[a] = 0.0
        for b in range(6):
            A6[a, b] = 0.0
    A6[3, 3], A6[4, 4], A6[5, 5] = P[_IXX], P[_IYY], P[_IZZ]
    A6[3, 5], A6[5, 3] = -P[_IXZ], -P[_IXZ]
    rotor = (0.0, 0.0, 0.0, 0.0)
    vel = (u, v, w, p, q, r)
    psi1 = P[_PSI0] + P[_OM] * t
    FR = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(N):
        o = wo + i * bs
        rotor = _elastic_blade(P, seg, harm, y, uc, i, N, lag, E, nf, nz, nb, dz, W, o, psi1,
                               vel, gv, wv, rotor)
        FR = (FR[0] + W[o], FR[1] + W[o + 1], FR[2] + W[o + 2], FR[3] + W[o + 3],
              FR[4] + W[o + 4], FR[5] + W[o + 5])
    Mtot = P[_MF] + N * P[_MB]
    A6[0, 0], A6[1, 1], A6[2, 2] = Mtot, Mtot, Mtot
    Tt, CTt, mu2t, lamt = _fuselage_loads(P, rhs, u, v, w, p, q, r, gv[0], gv[1], gv[2],
                                          wv[0], wv[1], wv[2], y[12 + 2 * N], uc[3])
    for a in range(6):
        rhs[a] += FR[a]
    _elastic_eliminate(mode, N, nb, W, wo, bs, A6, rhs, zb, aux)
    _elastic_rates(y, dy, aux, W, wo, bs, N, nb, dz, E, lag, FR)
    for a in range(6):
        dy[a] = zb[a]
    if mode == MODE_FREE:
        dy[6] = p + (q * sph + r * cph) * sth / cth
        dy[7] = q * cph - r * sph
        dy[8] = (q * sph + r * cph) / cth
    else:
        dy[6], dy[7], dy[8] = 0.0, 0.0, 0.0
    _inflow(P, dy, aux, N, u, v, w, p, q, r, y[9 + 2 * N], y[10 + 2 * N], y[11 + 2 * N],
            y[12 + 2 * N], rotor[1], rotor[2], rotor[3], rotor[0], Tt, CTt, mu2t, lamt)
