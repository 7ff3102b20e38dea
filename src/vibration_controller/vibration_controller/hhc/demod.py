"""Harmonic analysis over whole revolutions: the N/rev cos/sin of several channels, streamed
one sample per control step (pure numpy)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["Demodulator", "demodulate"]


class Demodulator:
    """Least-squares N/rev cos/sin of several channels over whole revolutions.

    Samples are added one per step with their azimuth; :meth:`add` returns True when
    the sample completed a revolution (the azimuth wrapped). Per window the fit is
    ``a = c + d s + z_c cos(N psi) + z_s sin(N psi) + y_c cos(2N psi) + y_s sin(2N psi)``
    (``s`` the sample index): normal equations accumulated per sample (no buffers).

    Parameters
    ----------
    n_channels : int
    harmonic : int
        N.
    """

    def __init__(self, n_channels: int, harmonic: int):
        self.nc = int(n_channels)
        self.N = int(harmonic)
        self._G = np.zeros((6, 6))
        self._B = np.zeros((6, self.nc))
        self._phi = np.zeros(6)
        self._outer = np.zeros((6, 6))
        self._outer_b = np.zeros((6, self.nc))
        self._aa = np.zeros(self.nc)       # sum of a^2 per channel (the residual, for se)
        self.n = 0
        self._psi_prev: float | None = None
        self.z = np.zeros(2 * self.nc)   # last result [z_c..., z_s...]

    def reset(self) -> None:
        """Forget the window and the azimuth: the next wrap starts a fresh window."""
        self.clear()
        self._psi_prev = None

    def clear(self) -> None:
        """Forget the window's sums, keeping the azimuth (the next sample starts a window)."""
        self._G[:] = 0.0
        self._B[:] = 0.0
        self._aa[:] = 0.0
        self.n = 0

    def wrapped(self, psi: float) -> bool:
        """Whether ``psi`` starts a new revolution; remembers ``psi`` for the next call.

        Parameters
        ----------
        psi : float
            Azimuth wrapped to [0, 2 pi) [rad].

        Returns
        -------
        bool
            True if ``psi`` is below the previous azimuth (it wrapped); False on the first
            call after :meth:`reset`.
        """
        prev = self._psi_prev
        self._psi_prev = psi
        return prev is not None and psi < prev

    def accumulate(self, a: np.ndarray, psi: float) -> None:
        """Add one sample to the window's normal equations.

        Parameters
        ----------
        a : ndarray, shape (n_channels,)
            The channels' values at this step.
        psi : float
            The azimuth of the sample [rad].
        """
        p = self._phi
        x = self.N * psi
        p[0] = 1.0
        p[1] = self.n
        p[2] = math.cos(x)
        p[3] = math.sin(x)
        p[4] = math.cos(2.0 * x)
        p[5] = math.sin(2.0 * x)
        np.multiply(p[:, None], p[None, :], out=self._outer)
        self._G += self._outer
        np.multiply(p[:, None], a[None, :], out=self._outer_b)
        self._B += self._outer_b
        self._aa += a * a
        self.n += 1

    def solve(self) -> np.ndarray:
        """The N/rev coefficients of the window so far.

        Returns
        -------
        ndarray, shape (2 n_channels,)
            ``[z_c..., z_s...]``; the same array is reused by the next call.

        Raises
        ------
        ValueError
            If the window holds fewer than 8 samples.
        numpy.linalg.LinAlgError
            If the normal equations are singular (the azimuth did not move).
        """
        if self.n < 8:
            raise ValueError(f"{self.n} samples in the window: too few for a harmonic fit")
        beta = np.linalg.solve(self._G, self._B)
        self.z[:self.nc] = beta[2]
        self.z[self.nc:] = beta[3]
        return self.z

    def std_errors(self) -> np.ndarray:
        """Standard errors of :meth:`solve`'s coefficients from the window's residual.

        Returns
        -------
        ndarray, shape (2 n_channels,)
            The white-noise formula ``sqrt(rss / (n - 6) (G^-1)_kk)``: a floor for coloured
            noise.

        Raises
        ------
        ValueError
            If the window holds fewer than 8 samples.
        """
        if self.n < 8:
            raise ValueError(f"{self.n} samples in the window: too few for a harmonic fit")
        beta = np.linalg.solve(self._G, self._B)
        rss = np.maximum(self._aa - np.einsum("ji,ji->i", beta, self._B), 0.0)
        Ginv = np.linalg.inv(self._G)
        s2 = rss / (self.n - 6)
        return np.concatenate([np.sqrt(s2 * Ginv[2, 2]), np.sqrt(s2 * Ginv[3, 3])])


def demodulate(a: np.ndarray, psi: np.ndarray, harmonic: int) -> np.ndarray:
    """The N/rev cosine and sine of whole-window samples (the streamed fit, in one call).

    Parameters
    ----------
    a : array_like, shape (n,) or (n, n_channels)
        Samples, one row per step.
    psi : array_like, shape (n,)
        Their azimuths [rad].
    harmonic : int
        N.

    Returns
    -------
    ndarray, shape (2 n_channels,)
        ``[z_c..., z_s...]``.

    Raises
    ------
    ValueError
        If fewer than 8 samples are given.
    """
    a = np.atleast_2d(np.asarray(a, float).T).T
    d = Demodulator(a.shape[1], harmonic)
    for ak, pk in zip(a, psi):
        d.accumulate(ak, float(pk))
    return d.solve().copy()

