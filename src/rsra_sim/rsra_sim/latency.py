"""Bounded-memory distribution of tick lateness for long real-time runs (no rclpy).

A real-time run of hours must not keep one float per step (4.6 KB/s at 500 Hz).
:class:`LatencyHistogram` counts values in log-spaced bins between ``lo`` and ``hi``
seconds (``bins_per_decade`` per factor 10), plus the exact count, sum and maximum:
fixed memory, O(1) per value. Quantiles are read from the bins, exact to the bin width
(200 bins per decade: within 1.2 % relative, or ``lo`` absolute at the bottom).
:class:`WindowedLatency` keeps the whole run and a sliding window of the last
``window``..``2 window`` values (two alternating histograms) for the periodic status.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["LatencyHistogram", "WindowedLatency"]


class LatencyHistogram:
    """Counts of non-negative values [s] in log-spaced bins (see module docstring).

    Bin 0 holds ``[0, lo)``, bin i >= 1 ``[lo 10^((i-1)/bpd), lo 10^(i/bpd))``, the last
    everything from ``hi`` up.

    Parameters
    ----------
    lo, hi : float
        Range of the log-spaced bins [s], ``0 < lo < hi``.
    bins_per_decade : int
        >= 1.

    Raises
    ------
    ValueError
        If not ``0 < lo < hi`` or ``bins_per_decade < 1``.

    Attributes
    ----------
    count : int
        Values added.
    total : float
        Their sum [s].
    max : float
        Their maximum [s] (0 when empty).
    """

    def __init__(self, lo: float = 1e-7, hi: float = 100.0, bins_per_decade: int = 200):
        if not (0 < lo < hi) or bins_per_decade < 1:
            raise ValueError("need 0 < lo < hi and bins_per_decade >= 1")
        self.lo, self.hi, self.bpd = float(lo), float(hi), int(bins_per_decade)
        self._log_lo = math.log10(self.lo)
        # bin 0: [0, lo); bin i >= 1: [lo 10^((i-1)/bpd), lo 10^(i/bpd)); last: >= hi
        self.n_bins = 2 + int(math.ceil((math.log10(hi) - self._log_lo) * self.bpd))
        self.counts = [0] * self.n_bins
        self.count = 0
        self.total = 0.0
        self.max = 0.0

    def add(self, x: float) -> None:
        """Count one value.

        Parameters
        ----------
        x : float
            [s], >= 0 (a negative value is counted in bin 0; NaN raises ValueError from
            ``int``).
        """
        self.count += 1
        self.total += x
        if x > self.max:
            self.max = x
        if x < self.lo:
            i = 0
        else:
            i = 1 + int((math.log10(x) - self._log_lo) * self.bpd)
            if i >= self.n_bins:
                i = self.n_bins - 1
        self.counts[i] += 1

    def reset(self) -> None:
        """Zero every count, the sum and the maximum."""
        self.counts = [0] * self.n_bins
        self.count = 0
        self.total = 0.0
        self.max = 0.0

    def _edges(self) -> np.ndarray:
        i = np.arange(self.n_bins - 1)
        return np.concatenate([[0.0], self.lo * 10.0 ** (i / self.bpd)])   # lower edges

    def quantiles(self, qs, others=()) -> list[float]:
        """Quantiles of this histogram merged with ``others``.

        Each is the geometric middle of the bin holding it (bin 0: ``lo / 2``), never above the
        exact maximum; the top rank is the exact maximum.

        Parameters
        ----------
        qs : iterable of float
            Probabilities in [0, 1].
        others : iterable of LatencyHistogram
            Histograms with the same bins, merged in.

        Returns
        -------
        list of float
            [s]; 0.0 for each when all are empty.

        Raises
        ------
        ValueError
            If another histogram has a different bin count (numpy broadcasting).
        """
        counts = np.array(self.counts, dtype=np.int64)
        mx = self.max
        for o in others:
            counts += np.asarray(o.counts, dtype=np.int64)
            mx = max(mx, o.max)
        n = int(counts.sum())
        if n == 0:
            return [0.0 for _ in qs]
        cum = np.cumsum(counts)
        lower = self._edges()
        out = []
        for q in qs:
            rank = min(n, max(1, int(math.ceil(q * n))))
            i = int(np.searchsorted(cum, rank))
            if rank == n:
                v = mx                       # the largest value is known exactly
            elif i == 0:
                v = self.lo / 2
            elif i >= self.n_bins - 1:
                v = mx
            else:
                v = lower[i] * 10.0 ** (0.5 / self.bpd)
            out.append(min(v, mx))
        return out


class WindowedLatency:
    """The whole run's histogram plus a sliding window of recent values (status p99).

    Parameters
    ----------
    window : int
        Values per half of the sliding window.
    **kw
        :class:`LatencyHistogram` arguments.

    Raises
    ------
    ValueError
        From :class:`LatencyHistogram`.

    Attributes
    ----------
    all : LatencyHistogram
        Every value of the run.
    """

    def __init__(self, window: int = 5000, **kw):
        self.all = LatencyHistogram(**kw)
        self._cur = LatencyHistogram(**kw)
        self._prev = LatencyHistogram(**kw)
        self.window = int(window)

    def add(self, x: float) -> None:
        """Count one value [s] in the whole run and the current window.

        Parameters
        ----------
        x : float
        """
        self.all.add(x)
        cur = self._cur
        cur.add(x)
        if cur.count >= self.window:
            self._prev, self._cur = cur, self._prev
            self._cur.reset()

    @property
    def count(self) -> int:
        """Values added over the whole run."""
        return self.all.count

    def recent_quantile(self, q: float) -> float:
        """Quantile over the last ``window`` to ``2 window`` values.

        Parameters
        ----------
        q : float
            Probability in [0, 1].

        Returns
        -------
        float
            [s]; 0.0 before any value.
        """
        return self._cur.quantiles([q], [self._prev])[0]
