"""The blade-element plant's integration kernels (numba): one RK4 step, the simulator step.

The physics is :func:`.dynamics.derivative` (rigid blades; elastic blades: the same
kernels in :mod:`.kernel_elastic`, chosen by :func:`kernels_of`); the packed inputs and sizes :mod:`.packing`; the
blade -> multiblade / model-state mapping :mod:`.model_map`. This module only integrates:
:func:`rk4_step` is the one RK4 of the plant; :func:`rk4_steps` (the simulator's sub-steps)
and :func:`march_rev` (trim and tests: the state at every step) both call it.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .dynamics import airfoil, derivative
from .model_map import mbc_from_blades, model_states
from .packing import (_N, _OM, AUX, MODE_FREE, MODE_FROZEN, MODE_PRESCRIBED, NAUX, NP, W_FIXED,
                      W_PER_BLADE, n_elastic, n_state, pack, scratch_size, scratch_size_of,
                      state_size)

__all__ = ["pack", "derivative", "airfoil", "rk4_step", "rk4_steps", "truth_samples", "march_rev", "plant_step",
           "state_derivative", "mbc_from_blades", "model_states", "n_state", "scratch_size",
           "NP", "NAUX", "AUX", "MODE_FREE", "MODE_FROZEN", "MODE_PRESCRIBED", "W_FIXED",
           "W_PER_BLADE", "n_elastic", "state_size", "scratch_size_of", "kernels_of"]


def kernels_of(P):
    """The integration kernels for the packed parameters P: this module (rigid blades) or
    :mod:`.kernel_elastic` (P carries elastic modes). The rigid ones are never branched: a
    branch in them changes the optimised code of the rigid derivative in its last bits."""
    import sys
    from .packing import _NEF, _NEZ
    if P[_NEF] + P[_NEZ] > 0:
        from . import kernel_elastic
        return kernel_elastic
    return sys.modules[__name__]


@njit(cache=True, error_model="numpy")
def rk4_step(t, y, uc, h, P, seg, harm, bdd, k1, k2, k3, k4, yt, aux, ax, W):
    """One classical RK4 step of length h from (t, y), y updated in place, uc held.

    k1 (n_y,) returns the derivative at the step start; aux (NAUX,) the diagnostics there;
    k2, k3, k4, yt (n_y,) and ax (NAUX,) are scratch."""
    n = y.shape[0]
    derivative(t, y, uc, P, seg, harm, bdd, k1, aux, W)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k1[i]
    derivative(t + 0.5 * h, yt, uc, P, seg, harm, bdd, k2, ax, W)
    for i in range(n):
        yt[i] = y[i] + 0.5 * h * k2[i]
    derivative(t + 0.5 * h, yt, uc, P, seg, harm, bdd, k3, ax, W)
    for i in range(n):
        yt[i] = y[i] + h * k3[i]
    derivative(t + h, yt, uc, P, seg, harm, bdd, k4, ax, W)
    for i in range(n):
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True, error_model="numpy")
def rk4_steps(t0, y, uc, h, nsub, P, seg, harm, samples, aux, W, knots):
    """``nsub`` RK4 sub-steps of length h from t0, y updated in place, uc held.

    samples (nsub, n_y): the derivative at each sub-step start (the exact continuous
    derivative at t0 + j h); knots (nsub, 6): the body velocities y[:6] there. aux:
    diagnostics at t0.
    """
    n = y.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    yt = np.empty(n)
    ax = np.empty(aux.shape[0])
    bdd = np.zeros(1)
    for j in range(nsub):
        for i in range(6):
            knots[j, i] = y[i]
        rk4_step(t0 + j * h, y, uc, h, P, seg, harm, bdd, k1, k2, k3, k4, yt,
                 aux if j == 0 else ax, ax, W)
        for i in range(n):
            samples[j, i] = k1[i]


@njit(cache=True, error_model="numpy")
def truth_samples(samples, knots, y_end, dy_end, h, truth):
    """The truth channel (M, 6) from ``nsub`` sub-steps, M a multiple of nsub.

    Sample m covers [t0 + m h / p, t0 + (m + 1) h / p) (p = M / nsub parts per sub-step) and
    is the mean of the acceleration at its two ends. The acceleration inside a sub-step is
    the derivative of the cubic Hermite through its end velocities and their exact
    derivatives (``knots``/``samples`` at the starts, ``y_end``/``dy_end`` at the end of the
    last one), so at p = 1 a sample is the mean of the exact derivatives at the sub-step's
    ends.
    """
    nsub = samples.shape[0]
    per = truth.shape[0] // nsub
    for j in range(nsub):
        for i in range(6):
            v0, a0 = knots[j, i], samples[j, i]
            if j + 1 < nsub:
                v1, a1 = knots[j + 1, i], samples[j + 1, i]
            else:
                v1, a1 = y_end[i], dy_end[i]
            dv = (v0 - v1) / h
            prev = a0
            for m in range(per):
                s = (m + 1.0) / per
                nxt = a1 if m + 1 == per else (6.0 * s * s - 6.0 * s) * dv + \
                    (3.0 * s * s - 4.0 * s + 1.0) * a0 + (3.0 * s * s - 2.0 * s) * a1
                truth[j * per + m, i] = 0.5 * (prev + nxt)
                prev = nxt


@njit(cache=True, error_model="numpy")
def march_rev(t0, y, uc, h, nsteps, P, seg, harm, samples, auxs, W, ys):
    """``nsteps`` RK4 steps of h from t0 (y in place): per step start the derivative
    (samples), the diagnostics (auxs) and the state (ys), shapes (nsteps, .)."""
    n = y.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    yt = np.empty(n)
    ax = np.empty(auxs.shape[1])
    bdd = np.zeros(1)
    for j in range(nsteps):
        for i in range(n):
            ys[j, i] = y[i]
        rk4_step(t0 + j * h, y, uc, h, P, seg, harm, bdd, k1, k2, k3, k4, yt, auxs[j], ax, W)
        for i in range(n):
            samples[j, i] = k1[i]


@njit(cache=True, error_model="numpy")
def plant_step(t, dt, psi_start, y, y_prev, uc, nsub, P, seg, harm, samples, aux, W, mean,
               want_acc, acc, x, mbc, mrate, ref, mbc_ref, s1, s2, s3, knots, t_end, dy_end,
               truth):
    """One simulator step in one call (the plant's hot path): RK4 sub-steps, the exact mean
    acceleration, the truth samples (:func:`truth_samples`; ``dy_end`` the derivative at the
    step end ``t_end`` (= t + dt, passed as the caller computes it), command still held), the model-state derivative at the step start (if want_acc)
    and the model states / MBC at the step end."""
    N = int(P[_N])
    Om = P[_OM]
    n = y.shape[0]
    for i in range(n):
        y_prev[i] = y[i]
    h = dt / nsub
    rk4_steps(t, y, uc, h, nsub, P, seg, harm, samples, aux, W, knots)
    for i in range(6):
        mean[i] = (y[i] - y_prev[i]) / dt
    ax = np.empty(aux.shape[0])
    bdd = np.zeros(1)
    derivative(t_end, y, uc, P, seg, harm, bdd, dy_end, ax, W)
    truth_samples(samples, knots, y, dy_end, h, truth)
    if want_acc:
        model_states(psi_start, y_prev, samples[0], True, N, Om, ref, mbc_ref, acc, s1, s2, s3)
    model_states(psi_start + Om * dt, y, y, False, N, Om, ref, mbc_ref, x, mbc, mrate, s3)


@njit(cache=True, error_model="numpy")
def state_derivative(t, psi, y, uc, P, seg, harm, bdd, dy, aux, W, ref, mbc_ref, out, s1, s2,
                     s3):
    """Model-state derivative (14,) at (t, y) with the controls uc, into out."""
    derivative(t, y, uc, P, seg, harm, bdd, dy, aux, W)
    model_states(psi, y, dy, True, int(P[_N]), P[_OM], ref, mbc_ref, out, s1, s2, s3)
