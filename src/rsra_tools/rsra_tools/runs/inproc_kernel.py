"""The in-process loop as one compiled call: linear plant + sensors + actuation + SAS +
supervised FS-LQR controller, step after step, without Python between them.

:func:`rsra_tools.runs.inproc.run_inproc` runs a scenario through here (the cores packed
and driven by :class:`rsra_tools.runs.compiled_loop.CompiledLoop`) when
:func:`rsra_tools.runs.compiled_loop.unsupported` finds nothing it cannot serve, else through
the Python loop over the cores. The compiled step is the same arithmetic as the cores, in the same order, on the same
arrays (the plant's joint state, the accelerometer's delay ring, the controller's filter
states are the cores' own buffers) and the same ``numpy.random.Generator`` (numba draws
from it exactly as numpy does, one value at a time in the cores' order), so the two loops
give bit-identical runs (``tests/test_inproc_kernel.py``). Numba without fastmath: no
contraction into fused multiply-adds, NaN and inf as in numpy.

What it serves: the linear plant without a rotor-speed ramp; the accelerometer sampling the
mean over the step at the c.g. lever arm (identity), any bias, noise, quantisation and
delay; every sensor noise and the azimuth encoder; the SAS (on or off); the FS-LQR
controller with time-domain filters, in any mode but ``estimated_rotor``, without a servo
model; the mixer with ``missed_command: hold``, no servo, with or without the first-order
lag; no link model, pipeline or excitation; every command on time (no ``intake``). What it
does not (the HHC, the blade-element plant, the rest) runs in Python, and
:func:`~rsra_tools.runs.compiled_loop.unsupported` names why.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from rsra_sim.blade_element.kernel import plant_step
from rsra_sim.plant_kernels import linear_step, scaled_abs_max_below_one
from rsra_sim.sensor_kernels import accel_errors, blade_sensing, fuselage_sensing
from vibration_controller.kernels import all_finite, filter_step, law_output, limit_output

__all__ = ["run_steps", "run_steps_be", "TWO_PI"]

TWO_PI = _TWO_PI = 2.0 * math.pi

# fst (float state): [sas p_f, controller fade, last valid input stamp]
# ist (int state): [accelerometer ring head, controller was active, filters primed]
# status: 0 ran to k1; 1 diverged (guard) at step k (returned)


@njit(cache=True)
def _measure(k, x, yaw, psi, omega, counts, S, A, out_rows, rec):
    """sensors(k) of a plant's model state ``x``, ``yaw`` and blade-1 azimuth ``psi``, whose
    true MBC coordinates and rates are already in ``S[13]``, ``S[14]``: the encoder, the
    fuselage and blade sensors (noise drawn now), the published rows. Returns the published
    azimuth."""
    rng, noise, nscale = S[0], S[1], S[2]
    if counts > 0:
        q = 2.0 * math.pi / counts
        psi = (math.floor(psi / q) + 0.5) * q
    for i in range(noise.shape[0]):
        noise[i] = rng.standard_normal()
    for i in range(noise.shape[0]):
        noise[i] *= nscale[i]
    fus, bf, bfr, mbc, mbc_rate = S[7], S[8], S[9], S[10], S[11]
    fuselage_sensing(x, S[3], yaw, noise, S[4], fus)
    blade_sensing(psi, omega, S[13], S[14], noise, S[5], S[6], S[12], S[15], S[16], S[17],
                  bf, bfr, mbc, mbc_rate)
    if not S[18]:               # no blade sensors: NaN after the draw
        bf[:] = np.nan
        bfr[:] = np.nan
        mbc[:] = np.nan
        mbc_rate[:] = np.nan
    az = psi % _TWO_PI
    if rec:
        out_rows[0][k] = A[5]
        out_rows[1][k] = fus
        out_rows[2][k] = az
        out_rows[3][k] = omega
        out_rows[4][k] = bf
        out_rows[5][k] = bfr
        out_rows[6][k] = mbc
        out_rows[7][k] = mbc_rate
    return az


@njit(cache=True)
def _sense(k, P, S, A, out_rows, rec):
    """sensors(k) on the linear plant (its joint state ``P[2]``)."""
    z, mbc_take, mbc_rate_take, i_psi, n = P[2], P[10], P[11], P[12], P[13]
    mbc_t, mbc_rate_t = S[13], S[14]
    for i in range(mbc_take.shape[0]):
        mbc_t[i] = z[mbc_take[i]]
        mbc_rate_t[i] = z[mbc_rate_take[i]]
    psi = P[14] + P[15] * k * P[16]
    return _measure(k, z[:n], z[i_psi], psi, P[15], P[17], S, A, out_rows, rec)


@njit(cache=True)
def _sense_be(k, B, S, A, out_rows, rec):
    """sensors(k) on the blade-element plant (model states ``B[16]``, MBC ``B[17]``,
    ``B[18]`` from its last step)."""
    S[13][:] = B[17]
    S[14][:] = B[18]
    psi = B[0] + B[1] * k * B[2]
    return _measure(k, B[16], B[5][8], psi, B[1], B[29], S, A, out_rows, rec)


@njit(cache=True)
def _sas(S, G, fst, u):
    """The SAS command from the sensed fuselage (``Sas.command``)."""
    f = S[7]
    if not G[0]:
        u[:] = 0.0
        return
    ib, ic, ia, it = G[1][0], G[1][1], G[1][2], G[1][3]
    kg = G[2]           # k_p, k_phi, k_q, k_theta, k_r, k_w, alpha
    p, q, r, phi, theta, w = f[3], f[4], f[5], f[6], f[7], f[2]
    u[ib] = kg[2] * q + kg[3] * theta
    u[ia] = kg[0] * fst[0] + kg[1] * phi
    u[it] = kg[4] * r
    u[ic] = kg[5] * w
    fst[0] += kg[6] * (p - fst[0])


@njit(cache=True)
def _faded(fade, target, period_s, fade_time_s):
    if fade_time_s <= 0.0:
        return target
    if fade < target:
        return min(target, fade + period_s / fade_time_s)
    if fade > target:
        return max(target, fade - period_s / fade_time_s)
    return fade


@njit(cache=True)
def _azimuth_filters(accel, src, a_prev, mats, z):
    """``AzimuthFilterBank.step`` with the step's matrices ``mats`` (nf, 6)."""
    for i in range(src.shape[0]):
        a = accel[src[i]]
        s_ = a_prev[i] + a
        z1, z2 = z[2 * i], z[2 * i + 1]
        z[2 * i] = mats[i, 0] * z1 + mats[i, 1] * z2 + mats[i, 4] * s_
        z[2 * i + 1] = mats[i, 2] * z1 + mats[i, 3] * z2 + mats[i, 5] * s_
        a_prev[i] = a


@njit(cache=True)
def _control(k, t, S, A, C, fst, ist):
    """``VibrationController.step`` (FS-LQR, no estimator or servo): returns
    (switched_on, stale, rate_limited, saturated)."""
    accel, fus, mbc, mbc_rate = A[5], S[7], S[10], S[11]
    rotor6, fus8, f2m = C[0], C[1], C[2]
    for i in range(3):
        rotor6[i] = mbc[i]
        rotor6[3 + i] = mbc_rate[i]
    for i in range(f2m.shape[0]):
        fus8[i] = fus[f2m[i]]
    use_fus = C[3]
    finite = all_finite(accel) and all_finite(rotor6) and (not use_fus or all_finite(fus8))
    if finite:
        fst[2] = t
    stale = t - fst[2] > C[4]                    # the stamp watchdog (all stamps are t)
    az_domain = C[27]
    mi = C[28][k] if az_domain else 0              # the step's azimuth matrices (-1: fault)
    az_fault = az_domain and mi < 0
    switched_on = C[5] and t >= C[6]
    active = switched_on and not stale and not az_fault
    if active and ist[1] == 0 and C[7] == 0:      # rising, filter_policy reset
        C[9][:] = 0.0
        ist[2] = 0
    z, src, a_prev, u_raw = C[9], C[10], C[11], C[16]
    if finite and not stale and not az_fault and (active or C[7] == 1):
        if ist[2] == 0:
            for i in range(src.shape[0]):
                a_prev[i] = accel[src[i]]
            ist[2] = 1
        if az_domain:
            _azimuth_filters(accel, src, a_prev, C[29][mi], z)
        else:
            filter_step(accel, src, a_prev, C[12], C[13], z, C[14])
        law_output(C[15], C[17], rotor6, C[18], fus8, C[19], use_fus, z, C[20], C[21])
        u_raw[:] = C[21]
    ist[1] = 1 if active else 0
    fst[1] = _faded(fst[1], 1.0 if active else 0.0, C[8], C[22])
    if fst[1] == 0.0:
        u_raw[:] = 0.0
    rl, sat = limit_output(u_raw, C[23], fst[1], C[24], C[25], C[26])
    return switched_on, stale, rl, sat


@njit(cache=True)
def _mix(X, cmd, have):
    """``Actuation.mix`` for commands on time under ``hold``, no servo: returns whether any
    source is decaying. ``cmd`` (2, m): SAS, controller; ``have`` which of them came."""
    trim, lo, hi, max_du, decay, lag_a = X[0], X[1], X[2], X[3], X[4], X[5]
    src_of, value, last_k, decaying, y, u, sat, rl = X[6], X[7], X[8], X[9], X[10], X[11], \
        X[12], X[13]
    m = trim.shape[0]
    total = trim.copy()
    any_decay = False
    for s in range(src_of.shape[0]):
        c = src_of[s]
        if c >= 0 and have[c]:
            ok = True
            acc = 0.0
            for i in range(m):
                if not math.isfinite(cmd[c, i]):
                    ok = False
                acc += abs(cmd[c, i])
            if ok and not acc < 1.7e308:      # math.fsum would overflow: not finite
                ok = False
            if ok:
                value[s, :] = cmd[c]
                last_k[s] += 1                # (received; only >= 0 matters here)
                decaying[s] = False
            else:
                decaying[s] = True
        if decaying[s]:
            for i in range(m):
                value[s, i] = value[s, i] * decay
            any_decay = True
        for i in range(m):
            total[i] += value[s, i]
    for i in range(m):
        y[i] = y[i] + lag_a * (total[i] - y[i]) if lag_a != 1.0 else total[i]
    for i in range(m):
        du = y[i] - u[i]
        lim = max_du[i]
        rl[i] = du > lim or du < -lim
        du = lim if du > lim else (-lim if du < -lim else du)
        ui = u[i] + du
        sat[i] = ui > hi[i] or ui < lo[i]
        u[i] = hi[i] if ui > hi[i] else (lo[i] if ui < lo[i] else ui)
    return any_decay


@njit(cache=True)
def _guard_ok(P):
    """``SimulatorCore._check_guard`` without raising: True when every bound holds."""
    z, g_inv = P[2], P[18]
    if scaled_abs_max_below_one(z, g_inv):
        return True
    g_idx, g_bound, mbc_take = P[19], P[20], P[10]
    for j in range(g_idx.shape[0]):
        if not abs(z[g_idx[j]]) < g_bound[j]:
            return False
    for j in range(3, mbc_take.shape[0]):
        if not abs(z[mbc_take[j]]) < g_bound[g_idx.shape[0] + j - 3]:
            return False
    return True


@njit(cache=True)
def _accelerometer(A, mean):
    """``Accelerometer.update`` (mean over the step, at the c.g.): noise, bias, LSB, delay."""
    rng, std, noisy, noise6, raw, bias, lsb, ring, out6 = (A[0], A[1], A[2], A[3], A[4], A[7],
                                                           A[8], A[9], A[5])
    raw[:] = mean
    if noisy:
        for i in range(6):
            noise6[i] = rng.standard_normal()
        for i in range(6):
            noise6[i] *= std[i]
    head = accel_errors(raw, bias, noise6, lsb, ring, A[10][0])
    A[10][0] = head
    out6[:] = ring[head]


@njit(cache=True)
def _apply(k, P, A, X, cmd, have):
    """apply(k) on the linear plant: mix, its exact step, the guard, the accelerometer.
    Returns (any source decaying, guard ok)."""
    any_decay = _mix(X, cmd, have)
    Md, T, z, nX, vel_idx, inv_dt, truth_flat, v0, tmp, mean = (P[0], P[1], P[2], P[3], P[4],
                                                               P[5], P[6], P[7], P[8], P[9])
    u = X[11]
    vstart = A[6]
    for i in range(vel_idx.shape[0]):
        vstart[i] = z[vel_idx[i]]
    for i in range(u.shape[0]):
        z[nX + i] = u[i]
    linear_step(Md, T, z, nX, vel_idx, inv_dt, truth_flat, v0, tmp, mean)
    if not _guard_ok(P):
        return any_decay, False
    _accelerometer(A, mean)
    return any_decay, True


@njit(cache=True)
def _guard_be(B):
    """The guard on the blade-element plant (model states and the higher MBC coordinates)."""
    x, g_idx, g_bound, mbc = B[16], B[27], B[28], B[17]
    for j in range(g_idx.shape[0]):
        if not abs(x[g_idx[j]]) < g_bound[j]:
            return False
    for j in range(3, mbc.shape[0]):
        if not abs(mbc[j]) < g_bound[g_idx.shape[0] + j - 3]:
            return False
    return True


@njit(cache=True)
def _apply_be(k, B, A, X, cmd, have):
    """apply(k) on the blade-element plant: mix, ``BladeElementPlant.step`` (its kernel's
    ``plant_step``), the guard, the accelerometer. Returns (any decaying, guard ok)."""
    any_decay = _mix(X, cmd, have)
    u = X[11]
    y, uc, trim = B[5], B[4], B[3]
    vstart = A[6]
    vstart[:] = y[:6]
    uc[:] = trim
    uc += u
    dt = B[2]
    plant_step(k * dt, dt, B[0] + B[1] * k * dt, y, B[6], uc, B[7], B[8], B[9], B[10], B[11],
               B[12], B[13], B[14], False, B[15], B[16], B[17], B[18], B[19], B[20], B[21],
               B[22], B[23], B[24], (k + 1) * dt, B[25], B[26])
    if not _guard_be(B):
        return any_decay, False
    _accelerometer(A, B[14])
    return any_decay, True


@njit(cache=True)
def _commands(k, t, S, A, G, C, R1, rec, has_sas, has_ctrl, fst, ist, cmd):
    """Step k's SAS and controller commands into ``cmd`` (2, m), and their rows."""
    on = stale = rl = sat = False
    if has_sas:
        _sas(S, G, fst, cmd[0])
    if has_ctrl:
        on, stale, rl, sat = _control(k, t, S, A, C, fst, ist)
        cmd[1, :] = C[26]
    if rec:
        if has_sas:
            R1[0][k] = cmd[0]
        if has_ctrl:
            R1[1][k] = cmd[1]
            fl = R1[2]
            fl[k, 0] = 1.0 if sat else 0.0
            fl[k, 1] = 1.0 if rl else 0.0
            fl[k, 2] = 1.0 if stale else 0.0
            R1[3][k] = fst[1]
            R1[4][k] = on
            R1[5][k] = C[9]


@njit(cache=True)
def _rows_applied(k, R2, truth, mean, A, X, any_decay):
    """Step k's truth and applied-command rows."""
    R2[0][k] = truth
    R2[1][k] = mean
    R2[2][k] = A[6]
    R2[3][k] = X[11]
    af = R2[4]
    af[k, 0] = 1.0 if X[12].any() else 0.0
    af[k, 1] = 1.0 if X[13].any() else 0.0
    af[k, 2] = 1.0 if any_decay else 0.0


@njit(cache=True, nogil=True)
def run_steps(k0, k1, P, S, A, G, C, X, R, rec, has_sas, has_ctrl, fst, ist, pns):
    """Steps ``k0 .. k1 - 1`` of the in-process loop on the linear plant, compiled (numba).

    Parameters
    ----------
    k0, k1 : int
        First step and end (exclusive) of the chunk.
    P, S, A, G, C, X, R : tuple
        The packed state of each part: ``P`` the linear plant's,
        ``S`` the sensors', ``A`` the accelerometer's (rng, noise, delay ring, head), ``G``
        the SAS's, ``C`` the supervised controller's, ``X`` the actuation's, and ``R`` the
        three groups of RunArrays rows (:class:`~rsra_tools.runs.compiled_loop.CompiledLoop`
        packs them; the cores' own buffers, updated in place).
    rec : bool
        Whether to write the rows of ``R``.
    has_sas, has_ctrl : bool
        Whether the SAS and the controller take part.
    fst : ndarray, shape (3,), float
        Float state ``[SAS p_f, controller fade, last valid input stamp]``, updated in place.
    ist : ndarray, shape (3,), int64
        Int state ``[unused, controller was active, filters primed]``, updated in place.
    pns : int
        Step period [ns]: step k's control time is ``k * pns * 1e-9`` [s].

    Returns
    -------
    (int, int)
        ``(k, status)``: ``(k1, 0)`` when every step ran; ``(k, 1)`` when the plant's guard
        tripped on step k (its pre-apply rows written, as the Python loop leaves them).
    """
    cmd = np.zeros((2, X[0].shape[0]))
    have = np.array([has_sas, has_ctrl])
    for k in range(k0, k1):
        _sense(k, P, S, A, R[0], rec)
        _commands(k, k * pns * 1e-9, S, A, G, C, R[1], rec, has_sas, has_ctrl, fst, ist, cmd)
        any_decay, ok = _apply(k, P, A, X, cmd, have)
        if not ok:
            return k, 1
        if rec:
            _rows_applied(k, R[2], P[21], P[9], A, X, any_decay)
    return k1, 0


@njit(cache=True, nogil=True)
def run_steps_be(k0, k1, B, S, A, G, C, X, R, rec, has_sas, has_ctrl, fst, ist, pns):
    """:func:`run_steps` on the blade-element plant (``B``: its arrays instead of ``P``).

    Bit-identical to the plant's own step because its kernels run without fastmath (with it,
    the kernel compiled inside this loop rounded the last bit differently).

    Parameters
    ----------
    k0, k1 : int
        First step and end (exclusive) of the chunk.
    B, S, A, G, C, X, R : tuple
        The packed state of each part: ``B`` the blade-element plant's,
        ``S`` the sensors', ``A`` the accelerometer's (rng, noise, delay ring, head), ``G``
        the SAS's, ``C`` the supervised controller's, ``X`` the actuation's, and ``R`` the
        three groups of RunArrays rows (:class:`~rsra_tools.runs.compiled_loop.CompiledLoop`
        packs them; the cores' own buffers, updated in place).
    rec : bool
        Whether to write the rows of ``R``.
    has_sas, has_ctrl : bool
        Whether the SAS and the controller take part.
    fst : ndarray, shape (3,), float
        Float state ``[SAS p_f, controller fade, last valid input stamp]``, updated in place.
    ist : ndarray, shape (3,), int64
        Int state ``[unused, controller was active, filters primed]``, updated in place.
    pns : int
        Step period [ns]: step k's control time is ``k * pns * 1e-9`` [s].

    Returns
    -------
    (int, int)
        ``(k, status)``: ``(k1, 0)`` when every step ran; ``(k, 1)`` when the plant's guard
        tripped on step k (its pre-apply rows written, as the Python loop leaves them).
    """
    cmd = np.zeros((2, X[0].shape[0]))
    have = np.array([has_sas, has_ctrl])
    for k in range(k0, k1):
        _sense_be(k, B, S, A, R[0], rec)
        _commands(k, k * pns * 1e-9, S, A, G, C, R[1], rec, has_sas, has_ctrl, fst, ist, cmd)
        any_decay, ok = _apply_be(k, B, A, X, cmd, have)
        if not ok:
            return k, 1
        if rec:
            _rows_applied(k, R[2], B[26], B[14], A, X, any_decay)
    return k1, 0
