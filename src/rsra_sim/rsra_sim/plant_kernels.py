"""Compiled per-step kernels of the linear plant (numba; no fastmath, so NaN and inf behave as
in numpy and the divergence guard sees them)."""
from __future__ import annotations

import functools

import numpy as np
from numba import njit

__all__ = ["warm_up", "linear_step", "scaled_abs_max_below_one"]


@njit(cache=True)
def linear_step(Md, T, z, n_x, vel_idx, inv_dt, truth_flat, v0, tmp, mean):
    """One exact ZOH step of the joint linear system, in place.

    ``z = [X; u]``: ``X <- Md z``. Before it: ``truth_flat <- T z`` (the accelerations at
    the step's truth points) and ``v0 <- X[vel_idx]``; after it:
    ``mean <- (X[vel_idx] - v0) * inv_dt``, the exact mean acceleration over the step.

    Parameters
    ----------
    Md : ndarray, shape (n_x, n_x + m)
        ``[Ad Bd]``.
    T : ndarray, shape (6 M, n_x + m)
        Truth map.
    z : ndarray, shape (n_x + m,)
        Joint state and held input; its first ``n_x`` entries are advanced.
    n_x : int
    vel_idx : ndarray of int, shape (6,)
        Indices of the body velocities in X.
    inv_dt : float
        1 / step [1/s].
    truth_flat : ndarray, shape (6 M,)
        Output [ft/s^2, rad/s^2].
    v0 : ndarray, shape (6,)
        Scratch: the velocities before the step.
    tmp : ndarray, shape (n_x,)
        Scratch.
    mean : ndarray, shape (6,)
        Output: mean acceleration over the step.

    Returns
    -------
    None
    """
    nc = z.shape[0]
    for r in range(T.shape[0]):
        a = 0.0
        for c in range(nc):
            a += T[r, c] * z[c]
        truth_flat[r] = a
    for i in range(vel_idx.shape[0]):
        v0[i] = z[vel_idx[i]]
    for r in range(n_x):
        a = 0.0
        for c in range(nc):
            a += Md[r, c] * z[c]
        tmp[r] = a
    for r in range(n_x):
        z[r] = tmp[r]
    for i in range(vel_idx.shape[0]):
        mean[i] = (z[vel_idx[i]] - v0[i]) * inv_dt


@njit(cache=True)
def scaled_abs_max_below_one(x, inv_bound):
    """Whether ``|x_i| * inv_bound_i < 1`` for every i of ``inv_bound``.

    Parameters
    ----------
    x : ndarray, shape (>= k,)
    inv_bound : ndarray, shape (k,)
        Reciprocal bounds (0: unbounded).

    Returns
    -------
    bool
        False at the first entry that is not below one (NaN and ``0 * inf`` compare
        False).
    """
    for i in range(inv_bound.shape[0]):
        if not abs(x[i]) * inv_bound[i] < 1.0:
            return False
    return True


@functools.cache   # once per process
def warm_up() -> None:
    """Compile (or load from numba's on-disk cache) the kernels for the plant's argument types.

    Returns
    -------
    None
    """
    z = np.zeros(4)
    i = np.zeros(1, dtype=np.int64)
    linear_step(np.zeros((3, 4)), np.zeros((2, 4)), z, 3, i, 1.0, np.zeros(2), np.zeros(1),
                np.zeros(3), np.zeros(1))
    scaled_abs_max_below_one(z, np.zeros(3))
