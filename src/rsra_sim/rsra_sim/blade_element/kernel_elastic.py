"""The integration kernels of :mod:`.kernel` for elastic blades (numba): the same code calling
:func:`.elastic.derivative_elastic`. A twin, not a branch in the rigid kernels: a branch there
changes the optimised code of the rigid derivative in its last bits, and the rigid plant must
stay identical to the bit (docs/notes/flexible.md).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .elastic import derivative_elastic as derivative
from .kernel import truth_samples
from .model_map import model_states
from .packing import _N, _OM

__all__ = ["derivative", "rk4_step", "rk4_steps", "truth_samples", "march_rev", "plant_step",
           "state_derivative", "model_states"]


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
