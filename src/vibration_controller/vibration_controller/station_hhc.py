"""Higher-harmonic control of chosen accelerometer stations (issue 30): the classic T-matrix
HHC on any set of sensed channels (station axes), pure numpy.

The N/rev of the sensed channels is ``z = z0 + T u`` (complex amplitudes: a channel is
``Re(z e^{i N psi})``, a control ``Re(u e^{i N psi})`` about its trim, ``psi`` the blade-1
azimuth). Every ``update_revs`` revolutions the law fits ``z`` over the last revolution by
least squares on ``[cos N psi, -sin N psi, 1]`` and moves the N/rev command towards the
minimum of ``J = z^H W z + u^H R u``:

    u <- u - gain (T^H W T + R)^-1 T^H W z

(a gain of 1 jumps to the minimum in one update on an exact T). ``T`` comes from an
identification (:mod:`rsra_tools.studies.station_hhc`). The controller sees sensed channels
only, never the truth.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StationHhcSpec", "StationHhc", "hhc_gain", "optimal_residual"]


@dataclass(frozen=True)
class StationHhcSpec:
    """Settings of :class:`StationHhc`.

    Attributes
    ----------
    harmonic : int            N (the blade count): the harmonic controlled
    weights : tuple           W diagonal, one per channel (0 = not controlled)
    control_weight : float    R = control_weight I [1/rad^2 in the units of W z^2]
    gain : float              update relaxation, 0 < gain <= 1
    update_revs : int         revolutions between updates (the fit uses the last one)
    switch_on_time_s : float  no command before
    """

    harmonic: int
    weights: tuple
    control_weight: float = 0.0
    gain: float = 0.5
    update_revs: int = 2
    switch_on_time_s: float = 1.0


def hhc_gain(T: np.ndarray, weights, control_weight: float) -> np.ndarray:
    """The HHC's gain ``(T^H W T + R)^-1 T^H W``.

    Parameters
    ----------
    T : ndarray, shape (nz, nu), complex
        The N/rev transfer from the commands to the channels.
    weights : sequence of float
        Weight per channel (nz), the diagonal of W.
    control_weight : float
        R = control_weight I.

    Returns
    -------
    ndarray, shape (nu, nz), complex

    Raises
    ------
    numpy.linalg.LinAlgError
        When the weighted T has no left inverse and R = 0.
    """
    W = np.diag(np.asarray(weights, float))
    TH = T.conj().T
    A = TH @ W @ T + control_weight * np.eye(T.shape[1])
    return np.linalg.solve(A, TH @ W)


def optimal_residual(T: np.ndarray, z0: np.ndarray, weights,
                     control_weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The HHC's converged command and the N/rev left on every channel.

    The minimum of J on the linear model ``z = z0 + T u``.

    Parameters
    ----------
    T : ndarray, shape (nz, nu), complex
    z0 : ndarray, shape (nz,), complex
        The uncontrolled N/rev of the channels.
    weights, control_weight
        As :func:`hhc_gain`.

    Returns
    -------
    u : ndarray, shape (nu,), complex
        The command.
    z : ndarray, shape (nz,), complex
        What is left.
    """
    u = -hhc_gain(T, weights, control_weight) @ z0
    return u, z0 + T @ u


class StationHhc:
    """The law, stepped once per simulator step.

    Parameters
    ----------
    spec : StationHhcSpec
    T : ndarray (nz, nu), complex
    period_s : float
        Step [s].
    """

    def __init__(self, spec: StationHhcSpec, T: np.ndarray, period_s: float):
        self.spec = spec
        self.T = np.asarray(T, complex)
        self.K = hhc_gain(self.T, spec.weights, spec.control_weight)
        self.dt = float(period_s)
        self.u = np.zeros(self.T.shape[1], complex)
        self._rows: list = []
        self._psi: list = []
        self._revs = 0
        self._last_rev: tuple | None = None
        self.updates = 0

    def _fit(self) -> np.ndarray:
        N = self.spec.harmonic
        p = N * np.asarray(self._psi)
        X = np.column_stack([np.cos(p), -np.sin(p), np.ones_like(p)])
        c, *_ = np.linalg.lstsq(X, np.asarray(self._rows), rcond=None)
        return c[0] + 1j * c[1]

    def step(self, t: float, azimuth: float, y: np.ndarray) -> np.ndarray:
        """This step's command; updated once per ``update_revs`` whole revolutions.

        Parameters
        ----------
        t : float
            Time [s]; zero command before ``switch_on_time_s``.
        azimuth : float
            Blade-1 azimuth [rad], unwrapped or wrapped.
        y : ndarray, shape (nz,)
            The sensed channels.

        Returns
        -------
        ndarray, shape (nu,)
            The command [rad].
        """
        if t < self.spec.switch_on_time_s:
            return np.zeros(self.u.size)
        # a new revolution: the azimuth wrapped (or its whole-turn count changed, unwrapped)
        rev = int(np.floor(azimuth / (2.0 * np.pi)))
        new_rev = self._last_rev is not None and (rev != self._last_rev[0]
                                                  or azimuth < self._last_rev[1])
        if new_rev and self._rows:
            self._revs += 1
            if self._revs % self.spec.update_revs == 0:
                z = self._fit()
                self.u = self.u - self.spec.gain * (self.K @ z)
                self.updates += 1
            self._rows, self._psi = [], []
        self._last_rev = (rev, float(azimuth))
        self._rows.append(np.asarray(y, float).copy())
        self._psi.append(float(azimuth))
        return np.real(self.u * np.exp(1j * self.spec.harmonic * azimuth))
