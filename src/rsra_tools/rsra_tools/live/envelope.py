"""Online N/rev and 2N/rev envelope: one harmonic fit per completed rotor revolution.

Pure numpy, no ROS. The fit is the analysis's own (:func:`rsra_tools.analysis.harmonic_fit`
with DC, trend and harmonics (1, 2) of ``N Omega``, the sample selection ``t0 <= t < t1`` of
``rsra analyze``'s windows), so the value for the window ``[t0, t1)`` is what ``rsra analyze``
reports for an "after" window placed on the same revolution (``--settle t0 - t_on``,
``--after`` one revolution; tested to 1 %).

Revolutions are ``[j T, (j + 1) T)`` with ``T = 2 pi / Omega`` (Omega: the latest RotorState
speed); a window is fitted as soon as a sample at or past its end arrives. The standard
errors (an FFT of the residual) are not computed online: the amplitude is the same without.

Units: time [s], Omega [rad/s], amplitudes in the signal's unit (ft/s^2, rad/s^2, rad).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis import harmonic_fit

__all__ = ["Revolution", "ChannelEnvelope", "RevolutionClock"]

#: Fewest samples in a revolution to fit it (the analysis's MIN_SAMPLES).
MIN_SAMPLES = 16
#: The first revolution fitted may start this fraction of a revolution before the first
#: sample (the truth channel's first point is half a sub-step after t = 0).
START_SLACK = 0.02


@dataclass
class Revolution:
    """The fit of one revolution ``[t0, t1)`` of one channel.

    Attributes
    ----------
    index : int
        Revolution number j (``t0 = j T`` for a constant speed).
    t0, t1 : float
        Window [s].
    n_rev, two_n_rev : ndarray, shape (m,)
        N/rev and 2N/rev amplitudes of the m signals [their units].
    samples : int
        Samples fitted.
    """
    index: int
    t0: float
    t1: float
    n_rev: np.ndarray
    two_n_rev: np.ndarray
    samples: int


@dataclass
class RevolutionClock:
    """Rotor reference shared by the channels: speed, blade count, azimuth phase, and the
    revolution boundaries derived from them."""
    omega: float = 0.0          # [rad/s]
    n_blades: int = 0
    phase0: float = 0.0         # N psi_1 at t = 0 [rad] (phase only; amplitudes ignore it)

    def set_rotor(self, t: float, azimuth: float, omega: float, n_blades: int) -> None:
        """Take a RotorState sample; one with ``omega <= 0`` or ``n_blades <= 0`` is ignored.

        Parameters
        ----------
        t : float
            Sample time [s].
        azimuth : float
            Blade-1 azimuth [rad]; sets the N/rev phase at t = 0.
        omega : float
            Rotor speed [rad/s].
        n_blades : int
            Blade count N.
        """
        if omega > 0 and n_blades > 0:
            self.omega, self.n_blades = float(omega), int(n_blades)
            self.phase0 = n_blades * math.remainder(azimuth - omega * t, 2 * math.pi)

    @property
    def ready(self) -> bool:
        """Whether a valid rotor sample (omega > 0, N > 0) has been taken."""
        return self.omega > 0 and self.n_blades > 0

    @property
    def period(self) -> float:
        """One revolution [s]."""
        return 2 * math.pi / self.omega

    @property
    def w(self) -> float:
        """The N/rev frequency ``N Omega`` [rad/s]."""
        return self.n_blades * self.omega


@dataclass
class ChannelEnvelope:
    """Accumulates ``(t, y)`` samples of m signals and fits each completed revolution.

    Parameters
    ----------
    clock : RevolutionClock
    m : int
        Signals per sample (6 accelerations, 4 commands).
    capacity : int
        Sample buffer size; must hold more than one revolution (grown if not).
    """
    clock: RevolutionClock
    m: int
    capacity: int = 4096
    _t: np.ndarray = field(init=False, repr=False)
    _y: np.ndarray = field(init=False, repr=False)
    _n: int = field(default=0, init=False, repr=False)
    _t0: float | None = field(default=None, init=False, repr=False)
    _index: int = field(default=0, init=False, repr=False)

    def __post_init__(self):
        self._t = np.empty(self.capacity)
        self._y = np.empty((self.capacity, self.m))

    def add(self, t, y) -> list[Revolution]:
        """Append samples and fit the revolutions they complete.

        Nothing is kept before the clock is ready. A revolution with fewer than
        :data:`MIN_SAMPLES` samples is passed over without a fit.

        Parameters
        ----------
        t : float or array_like, shape (n,)
            Sample times [s], increasing.
        y : array_like, shape (n, m)
            The m signals at those times.

        Returns
        -------
        list of Revolution
            The revolutions completed (usually none or one).

        Raises
        ------
        ValueError
            ``y`` does not reshape to (n, m).
        """
        t = np.atleast_1d(np.asarray(t, float))
        y = np.asarray(y, float).reshape(len(t), self.m)
        if not self.clock.ready or len(t) == 0:
            return []
        if self._t0 is None:    # the first revolution that starts within 2 % of T before t
            T = self.clock.period
            self._index = int(math.ceil(t[0] / T - START_SLACK))
            self._t0 = self._index * T
        if self._n + len(t) > len(self._t):
            self._grow(self._n + len(t))
        self._t[self._n:self._n + len(t)] = t
        self._y[self._n:self._n + len(t)] = y
        self._n += len(t)
        done = []
        while True:
            t1 = self._t0 + self.clock.period
            if not self._t[self._n - 1] >= t1:
                break
            done.extend(self._fit(self._t0, t1))
            self._drop_before(t1)
            self._t0 = t1
            self._index += 1
        return done

    def _fit(self, t0: float, t1: float) -> list[Revolution]:
        tt, yy = self._t[:self._n], self._y[:self._n]
        sel = (tt >= t0) & (tt < t1)             # the analysis's in_window
        n = int(sel.sum())
        if n < MIN_SAMPLES:
            return []
        f = harmonic_fit(tt[sel], yy[sel], self.clock.w, (1, 2), phase0=self.clock.phase0,
                         se=False)
        return [Revolution(self._index, t0, t1, f.amplitude[0].copy(), f.amplitude[1].copy(), n)]

    def _drop_before(self, t1: float) -> None:
        keep = int(np.searchsorted(self._t[:self._n], t1, side="left"))
        rest = self._n - keep
        self._t[:rest] = self._t[keep:self._n]
        self._y[:rest] = self._y[keep:self._n]
        self._n = rest

    def _grow(self, need: int) -> None:
        cap = max(need, 2 * len(self._t))
        t, y = np.empty(cap), np.empty((cap, self.m))
        t[:self._n], y[:self._n] = self._t[:self._n], self._y[:self._n]
        self._t, self._y = t, y
