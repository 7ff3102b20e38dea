"""Multiblade coordinate (MBC) transform of Gupta & Du Val (1981), Eq. 1, for any N >= 2.

Blade ``i = 1..N`` sits at azimuth ``psi_i = psi_1 + 2 pi (i - 1) / N`` [rad]. Its flap
angle [rad] is expanded in the N multiblade coordinates

    beta_i = beta_0 + sum_{n=1}^{K} (beta_nc cos(n psi_i) + beta_ns sin(n psi_i))
             [+ beta_{N/2} (-1)^i]                       (even N only)

with ``K = (N - 1) // 2``. MBC order is ``beta_0, beta_1c, beta_1s, beta_2c, beta_2s, ...,
[beta_N/2]`` (reactionless/differential coordinate last). In matrix form
``blade = L(psi_1) @ mbc`` with ``L`` of shape (N, N).

The columns of ``L`` are orthogonal over the N blades, so the inverse is closed-form,
``L^-1 = diag(1/N, 2/N, ..., 2/N, [1/N]) L^T`` (no matrix inversion).

Rates include the azimuth term: with ``psi_1_dot = Omega`` [rad/s],
``blade_rate = L mbc_rate + Omega dL/dpsi mbc``.
"""
from __future__ import annotations

import numpy as np

__all__ = ["mbc_names", "mbc_matrix", "mbc_matrix_derivative", "mbc_inverse_matrix",
           "blades_to_mbc", "mbc_to_blades", "blades_to_mbc_rates", "mbc_to_blades_rates",
           "blade_azimuths"]


def _check_n(n_blades: int) -> int:
    n = int(n_blades)
    if n != n_blades or n < 2:
        raise ValueError(f"n_blades must be an integer >= 2, got {n_blades!r}")
    return n


def mbc_names(n_blades: int) -> list[str]:
    """Names of the N multiblade coordinates in MBC order.

    Parameters
    ----------
    n_blades : int
        Number of blades N >= 2.

    Returns
    -------
    list of str, length N
        ``['beta_0', 'beta_1c', 'beta_1s', ..., ['beta_N/2']]``, e.g. for N = 4
        ``['beta_0', 'beta_1c', 'beta_1s', 'beta_2']``.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = _check_n(n_blades)
    names = ["beta_0"]
    for h in range(1, (n - 1) // 2 + 1):
        names += [f"beta_{h}c", f"beta_{h}s"]
    if n % 2 == 0:
        names.append(f"beta_{n // 2}")
    return names


def blade_azimuths(n_blades: int, psi1: float) -> np.ndarray:
    """Blade azimuths ``psi_i = psi1 + 2 pi (i - 1) / N``, i = 1..N.

    Parameters
    ----------
    n_blades : int
        Number of blades N >= 2.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    ndarray, shape (N,)
        Azimuths [rad], not wrapped.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = _check_n(n_blades)
    return psi1 + 2.0 * np.pi * np.arange(n) / n


def mbc_matrix(n_blades: int, psi1: float) -> np.ndarray:
    """Transform ``L`` with ``blade = L @ mbc`` (paper Eq. 1).

    Parameters
    ----------
    n_blades : int
        Number of blades N >= 2.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    L : ndarray, shape (N, N)
        Row i: ``[1, cos psi_i, sin psi_i, ..., cos K psi_i, sin K psi_i, [(-1)^i]]``
        with blades numbered i = 1..N.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = _check_n(n_blades)
    psi = blade_azimuths(n, psi1)
    out = np.empty((n, n))
    out[:, 0] = 1.0
    for h in range(1, (n - 1) // 2 + 1):
        out[:, 2 * h - 1] = np.cos(h * psi)
        out[:, 2 * h] = np.sin(h * psi)
    if n % 2 == 0:
        out[:, -1] = (-1.0) ** np.arange(1, n + 1)
    return out


def mbc_matrix_derivative(n_blades: int, psi1: float) -> np.ndarray:
    """Azimuth derivative ``dL/dpsi`` of :func:`mbc_matrix`.

    Parameters
    ----------
    n_blades : int
        Number of blades N >= 2.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    ndarray, shape (N, N)
        ``dL/dpsi`` [1/rad]; zero in the ``beta_0`` and ``beta_N/2`` columns.

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = _check_n(n_blades)
    psi = blade_azimuths(n, psi1)
    out = np.zeros((n, n))
    for h in range(1, (n - 1) // 2 + 1):
        out[:, 2 * h - 1] = -h * np.sin(h * psi)
        out[:, 2 * h] = h * np.cos(h * psi)
    return out


def _inverse_weights(n: int) -> np.ndarray:
    w = np.full(n, 2.0 / n)
    w[0] = 1.0 / n
    if n % 2 == 0:
        w[-1] = 1.0 / n
    return w


def mbc_inverse_matrix(n_blades: int, psi1: float) -> np.ndarray:
    """Closed-form inverse ``L^-1 = diag(1/N, 2/N, ..., 2/N, [1/N]) L^T``: ``mbc = L^-1 @ blade``.

    Parameters
    ----------
    n_blades : int
        Number of blades N >= 2.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    ndarray, shape (N, N)

    Raises
    ------
    ValueError
        If ``n_blades`` is not an integer >= 2.
    """
    n = _check_n(n_blades)
    return _inverse_weights(n)[:, None] * mbc_matrix(n, psi1).T


def mbc_to_blades(mbc, psi1: float) -> np.ndarray:
    """Blade flap angles from the MBC vector: ``blade = L(psi1) @ mbc``.

    Parameters
    ----------
    mbc : array_like, shape (N,)
        Multiblade coordinates in MBC order [rad]; N is taken from its length.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    ndarray, shape (N,)
        Blade flap angles [rad], blade 1 first.

    Raises
    ------
    ValueError
        If the vector has fewer than 2 entries.
    """
    mbc = np.asarray(mbc, dtype=float)
    return mbc_matrix(mbc.shape[0], psi1) @ mbc


def blades_to_mbc(blade, psi1: float) -> np.ndarray:
    """MBC vector from blade flap angles: ``mbc = L^-1(psi1) @ blade``.

    Parameters
    ----------
    blade : array_like, shape (N,)
        Blade flap angles [rad], blade 1 first; N is taken from its length.
    psi1 : float
        Azimuth of blade 1 [rad].

    Returns
    -------
    ndarray, shape (N,)
        Multiblade coordinates in MBC order [rad].

    Raises
    ------
    ValueError
        If the vector has fewer than 2 entries.
    """
    blade = np.asarray(blade, dtype=float)
    return mbc_inverse_matrix(blade.shape[0], psi1) @ blade


def mbc_to_blades_rates(mbc, mbc_rate, psi1: float, omega: float):
    """Blade angles and rates from MBC angles and rates.

    Parameters
    ----------
    mbc, mbc_rate : array_like, shape (N,)
        MBC coordinates [rad] and their time derivatives [rad/s].
    psi1 : float
        Azimuth of blade 1 [rad].
    omega : float
        Rotor speed ``d psi1/dt`` [rad/s].

    Returns
    -------
    blade, blade_rate : ndarray, shape (N,)
        ``blade = L mbc``; ``blade_rate = L mbc_rate + omega dL/dpsi mbc`` [rad, rad/s].

    Raises
    ------
    ValueError
        If the vector has fewer than 2 entries.
    """
    mbc = np.asarray(mbc, dtype=float)
    n = mbc.shape[0]
    L = mbc_matrix(n, psi1)
    dL = mbc_matrix_derivative(n, psi1)
    return L @ mbc, L @ np.asarray(mbc_rate, dtype=float) + omega * (dL @ mbc)


def blades_to_mbc_rates(blade, blade_rate, psi1: float, omega: float):
    """MBC angles and rates from blade angles and rates (inverse of :func:`mbc_to_blades_rates`).

    Parameters
    ----------
    blade, blade_rate : array_like, shape (N,)
        Blade flap angles [rad] and their time derivatives [rad/s].
    psi1 : float
        Azimuth of blade 1 [rad].
    omega : float
        Rotor speed ``d psi1/dt`` [rad/s].

    Returns
    -------
    mbc, mbc_rate : ndarray, shape (N,)
        ``mbc = L^-1 blade``; ``mbc_rate = L^-1 (blade_rate - omega dL/dpsi mbc)`` [rad, rad/s].

    Raises
    ------
    ValueError
        If the vector has fewer than 2 entries.
    """
    blade = np.asarray(blade, dtype=float)
    n = blade.shape[0]
    Linv = mbc_inverse_matrix(n, psi1)
    dL = mbc_matrix_derivative(n, psi1)
    mbc = Linv @ blade
    return mbc, Linv @ (np.asarray(blade_rate, dtype=float) - omega * (dL @ mbc))
