"""The largest spectral line off the N/rev harmonics, its level and its growth (pure numpy).

A controller that cancels N/rev can leave a loop mode ringing (the lag / cyclic-flap mode of a
thinly damped loop, 26.7 rad/s on the blade-element plant) or growing, while the N/rev windows
still read 45-55 dB. In a window ``[t0, t1)`` of one axis:

1. **Search.** The N/rev harmonics ``k N Omega`` (k = 0, 1, ... up to the band's top), a mean
   and a trend are fitted and removed; the residual's Hann-tapered, zero-padded periodogram is
   searched over ``[SEARCH_MIN_HZ, SEARCH_MAX_NREV x N/rev]`` *outside* a guard band of
   ``GUARD_BINS / T`` around every harmonic (the fitted harmonics' notch and leakage); the
   peak is refined by parabolic interpolation.
2. **Level.** At the found frequency ``f`` a sinusoid is fitted by least squares together with
   the harmonics, a mean and a trend, with its standard error from the residual PSD near
   ``f`` (the rule of :mod:`rsra_common.harmonic_fit`); its 95 % interval is the Rice interval of
   :func:`~.bounds.amplitude_interval`.
3. **Detection.** The line is ``detected`` when its level exceeds the 95 % quantile of the
   *largest* of the search band's independent bins under noise alone (Rayleigh bins: the
   search looks in many places, so one bin's 97.5 % quantile is not enough).
4. **Growth.** An exponential envelope ``e^{g (t - t_mid)} (a cos 2 pi f t + b sin 2 pi f t)``
   (with a mean and trend) is fitted to the harmonic-free residual: ``g`` by a profiled
   least-squares search, its standard error from the Jacobian of the model in ``(g, f, a, b)``
   with the white-equivalent residual variance ``G(f) fs / 2`` (the same local PSD as the
   level's), widened by :func:`~.bounds.se_factor` for the estimated PSD; ``growth_ci95`` is
   ``g -/+ 1.96 x that``.

The line is **flagged** on the headline axes (:data:`FLAG_AXES`) when it is detected and
either grows (``growth_ci95[0] > 0``) or its level's 95 % lower bound exceeds the N/rev level
fitted in the same window by :data:`DOMINANT_DB` (20 dB; :func:`judge_line` says why the N/rev
point estimate). The guard bands widen with the rotor speed's range in the window (a speed
ramp smears the harmonics). A growth that runs to :data:`GROWTH_MAX_E_FOLDS` over the window
is a transient at one end of it, not a line: not resolved. Every window is judged on step
means (one sample per simulator step; the truth channel's M points averaged).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from rsra_common.interfaces import ROTOR_STATE as ROTOR

from .bounds import LEVEL, amplitude_interval, se_factor
from .harmonics import residual_psd_near

__all__ = ["OffHarmonic", "off_harmonic_line", "search_band", "growth_fit", "judge_line",
           "window_off_harmonic", "DOMINANT_DB", "GUARD_BINS",
           "SEARCH_MIN_HZ", "SEARCH_MAX_NREV"]

#: Lowest frequency searched [Hz] (below it: the fuselage's slow modes and drift).
SEARCH_MIN_HZ = 1.0
#: Highest frequency searched, in multiples of N/rev.
SEARCH_MAX_NREV = 4.5
#: Guard half-width around every N/rev harmonic [bins of 1/T]: the Hann main lobe (2 bins)
#: plus the fitted harmonic's notch.
GUARD_BINS = 3.0
#: A detected line this far above the N/rev level (the line at its 95 % lower bound) is
#: flagged [dB].
DOMINANT_DB = 20.0
#: Largest envelope change searched over a window [e-folds]: a fit that runs to it is a
#: transient at one end of the window (a step, the start-up), not an exponential line.
GROWTH_MAX_E_FOLDS = 8.0
#: The axes a window is flagged on: the headline axes, as for a fall (:mod:`.run_windows`).
#: The others are reported and judged (``grows``, ``dominant``) but not flagged: each judged
#: axis is one more chance of a 2.5 % false ``grows``.
FLAG_AXES = ("w_dot", "p_dot", "q_dot")
#: Fewest samples per window.
MIN_SAMPLES = 64
_PAD = 8
_Z = float(stats.norm.ppf(0.5 * (1.0 + LEVEL)))


@dataclass
class OffHarmonic:
    """The largest off-harmonic line of one window (amplitudes in the signal's unit).

    Attributes
    ----------
    freq_hz : float
    level, level_se : float
        Least-squares sinusoid amplitude at ``freq_hz`` and its standard error.
    level_ci95 : (float, float)
        Rice 95 % interval of the amplitude.
    growth_per_s : float
        Exponential envelope rate [1/s] (> 0 grows).
    growth_ci95 : (float, float)
    detection_threshold : float
        Level that noise alone exceeds somewhere in the search band in 5 % of windows.
    detected : bool
    """
    freq_hz: float
    level: float
    level_se: float
    level_ci95: tuple[float, float]
    growth_per_s: float
    growth_ci95: tuple[float, float]
    detection_threshold: float
    detected: bool

    def as_dict(self) -> dict:
        """The line as a JSON-ready dict of its eight fields (tuples as lists)."""
        return {"freq_hz": self.freq_hz, "level": self.level, "level_se": self.level_se,
                "level_ci95": list(self.level_ci95), "growth_per_s": self.growth_per_s,
                "growth_ci95": list(self.growth_ci95),
                "detection_threshold": self.detection_threshold, "detected": self.detected}


def search_band(f_hz: np.ndarray, nrev_hz: float, duration_s: float, fs: float,
                spread: float = 0.0) -> np.ndarray:
    """Boolean mask, shape of ``f_hz``, of the frequencies searched for an off-harmonic line.

    Inside ``[SEARCH_MIN_HZ, SEARCH_MAX_NREV N/rev]`` (and at most 0.45 fs), outside
    ``GUARD_BINS / T + k spread nrev_hz`` of every N/rev harmonic k >= 0.

    Parameters
    ----------
    f_hz : ndarray
        Frequencies [Hz].
    nrev_hz : float
        N/rev [Hz], > 0.
    duration_s : float
        Window length T [s].
    fs : float
        Sample rate [Hz].
    spread : float
        The rotor speed's relative range in the window (smears harmonic k over
        ``k spread nrev_hz``).
    """
    top = min(SEARCH_MAX_NREV * nrev_hz, 0.45 * fs)
    use = (f_hz >= SEARCH_MIN_HZ) & (f_hz <= top)
    for k in range(int(top / nrev_hz) + 2):
        guard = GUARD_BINS / duration_s + k * spread * nrev_hz
        use &= np.abs(f_hz - k * nrev_hz) > guard
    return use


def _harmonic_list(nrev_hz: float, fs: float) -> list[float]:
    """Angular frequencies [rad/s] of the N/rev harmonics fitted (k >= 1, below 0.45 fs)."""
    top = min((SEARCH_MAX_NREV + 1) * nrev_hz, 0.45 * fs)
    return [2 * math.pi * k * nrev_hz for k in range(1, int(top / nrev_hz) + 1)]


def _peak(t, resid, nrev_hz: float, fs: float, spread: float) -> tuple[float, int] | None:
    """Frequency of the residual's largest periodogram line in the band, and the number of
    independent (1/T) bins searched; None when the band is empty."""
    n = len(t)
    T = n / fs
    nfft = 1 << int(math.ceil(math.log2(n * _PAD)))
    spec = np.abs(np.fft.rfft(resid * np.hanning(n), nfft))
    f = np.fft.rfftfreq(nfft, 1.0 / fs)
    use = search_band(f, nrev_hz, T, fs, spread)
    if not use.any():
        return None
    i = int(np.flatnonzero(use)[np.argmax(spec[use])])
    df = f[1] - f[0]
    fi = f[i]
    if 0 < i < len(spec) - 1 and use[i - 1] and use[i + 1]:
        a, b, c = np.log(spec[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        if den < 0:
            fi = f[i] + 0.5 * (a - c) / den * df
    return float(fi), max(int(round(use.sum() * df * T)), 1)


class _Envelope:
    """Profiled least squares of ``c0 + c1 s + e^{g s} (a cos 2 pi f s + b sin 2 pi f s)``."""

    def __init__(self, s: np.ndarray, r: np.ndarray):
        self.s, self.r = s, r
        self.X = np.empty((len(s), 4))
        self.X[:, 0] = 1.0
        self.X[:, 1] = s

    def solve(self, g: float, f_hz: float) -> tuple[float, np.ndarray]:
        """``(rss, [c0, c1, a, b])`` at growth ``g`` and frequency ``f_hz``."""
        e = np.exp(g * self.s)
        ph = 2 * math.pi * f_hz * self.s
        X = self.X
        np.multiply(e, np.cos(ph), out=X[:, 2])
        np.multiply(e, np.sin(ph), out=X[:, 3])
        beta = np.linalg.solve(X.T @ X, X.T @ self.r)
        res = self.r - X @ beta
        return float(res @ res), beta

    def jacobian(self, beta: np.ndarray) -> np.ndarray:
        """Columns d/d(c0, c1, a, b, g, f) at the last :meth:`solve`."""
        X, s = self.X, self.s
        a, b = beta[2], beta[3]
        d_g = s * (X[:, 2] * a + X[:, 3] * b)
        d_f = 2 * math.pi * s * (-a * X[:, 3] + b * X[:, 2])
        return np.column_stack([X, d_g, d_f])


def _golden(cost, lo: float, hi: float, iters: int = 30) -> float:
    """Minimum of a unimodal ``cost`` on ``[lo, hi]``."""
    ratio = (math.sqrt(5) - 1) / 2
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = cost(x1), cost(x2)
    for _ in range(iters):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - ratio * (hi - lo)
            f1 = cost(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + ratio * (hi - lo)
            f2 = cost(x2)
    return 0.5 * (lo + hi)


def growth_fit(t, resid, f_hz: float, fs: float, fitted_hz) -> tuple[float, float, float]:
    """An exponential envelope fitted to ``resid`` near ``f_hz``.

    ``g`` by a profiled search at ``f_hz``, then ``g`` and ``f`` together by Gauss-Newton
    with the linear terms (mean, trend, cos, sin) profiled out.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], spanning a nonzero duration.
    resid : array_like, shape (n,)
        Signal with the N/rev harmonics already removed.
    f_hz : float
        Starting frequency of the line [Hz].
    fs : float
        Sample rate [Hz].
    fitted_hz : list of float
        The frequencies removed from ``resid`` [Hz], left out of its residual PSD.

    Returns
    -------
    g : float
        Envelope growth rate [1/s] (> 0 grows).
    se_g : float
        Its estimated standard error [1/s], not yet widened; inf where the growth is not
        resolved (the fit at its bound, :data:`GROWTH_MAX_E_FOLDS` / T, or a degenerate
        Jacobian).
    f : float
        Refined frequency [Hz].
    """
    s = np.asarray(t, float) - 0.5 * (t[0] + t[-1])
    env = _Envelope(s, np.asarray(resid, float))
    g_max = GROWTH_MAX_E_FOLDS / float(s[-1] - s[0])
    grid = np.linspace(-g_max, g_max, 41)
    i = int(np.argmin([env.solve(g, f_hz)[0] for g in grid]))
    g = _golden(lambda x: env.solve(x, f_hz)[0], grid[max(i - 1, 0)],
                grid[min(i + 1, len(grid) - 1)])
    f = f_hz
    rss, beta = env.solve(g, f)
    for _ in range(8):                        # Gauss-Newton on (g, f)
        J = env.jacobian(beta)
        step = np.linalg.lstsq(J, env.r - env.X @ beta, rcond=None)[0]
        g_new, f_new = g + step[4], f + step[5]
        if not (abs(g_new) <= g_max and abs(f_new - f_hz) < 2.0 / (s[-1] - s[0])):
            break
        rss_new, beta_new = env.solve(g_new, f_new)
        if rss_new > rss:
            break
        g, f, rss, beta = g_new, f_new, rss_new, beta_new
        if abs(step[4]) < 1e-6 and abs(step[5]) < 1e-7:
            break
    if abs(g) > 0.95 * g_max:
        # the envelope runs to the search bound: a transient at one end of the window (a
        # step, a start-up), not an exponential line; its growth is not resolved
        return float(g), math.inf, float(f)
    J = env.jacobian(beta)
    G = residual_psd_near(env.r - env.X @ beta, fs, f, fitted_hz + [f])
    cov = np.linalg.pinv(J.T @ J) * (float(G) * fs / 2.0)
    se_g = math.sqrt(max(cov[4, 4], 0.0))
    return float(g), (se_g if se_g > 0 else math.inf), float(f)


def _design(t: np.ndarray, w_rad: list[float]) -> np.ndarray:
    """``[1, t - t_mid, cos(w t)..., sin(w t)...]``."""
    arg = np.outer(t, w_rad)
    return np.column_stack([np.ones_like(t), t - 0.5 * (t[0] + t[-1]), np.cos(arg),
                            np.sin(arg)])


def line_level(t, y, f_hz: float, harm: list[float], fs: float) -> tuple[float, float]:
    """``(amplitude, se)`` of a sinusoid at ``f_hz`` fitted with the harmonics ``harm``
    [rad/s], a mean and a trend; ``se`` from the residual PSD near ``f_hz`` (the
    :mod:`rsra_common.harmonic_fit` rule, for the one line)."""
    w = [2 * math.pi * f_hz] + harm
    X = _design(t, w)
    V = np.linalg.inv(X.T @ X)
    beta = V @ (X.T @ y)
    a, b = beta[2], beta[2 + len(w)]
    amp = math.hypot(a, b)
    G = residual_psd_near(y - X @ beta, fs, f_hz, [0.0] + [x / (2 * math.pi) for x in w])
    ia, ib = 2, 2 + len(w)
    ga, gb = (a / amp, b / amp) if amp > 0 else (math.sqrt(0.5), math.sqrt(0.5))
    q = ga ** 2 * V[ia, ia] + gb ** 2 * V[ib, ib] + 2 * ga * gb * V[ia, ib]
    return amp, float(math.sqrt(float(G) * fs / 2.0 * q))


def off_harmonic_line(t, y, nrev_hz: float, spread: float = 0.0) -> OffHarmonic | None:
    """The largest off-harmonic line of one window (see the module docstring), or None.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Uniformly sampled window [s] and signal.
    nrev_hz : float
        N/rev [Hz].
    spread : float
        Relative range of the rotor speed over the window (widens the guard bands).

    Returns
    -------
    OffHarmonic or None
        None with fewer than :data:`MIN_SAMPLES` samples or an empty search band.
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if len(t) < MIN_SAMPLES:
        return None
    fs = 1.0 / float(np.median(np.diff(t)))
    harm = _harmonic_list(nrev_hz, fs)
    X = _design(t, harm)
    resid = y - X @ np.linalg.lstsq(X, y, rcond=None)[0]
    found = _peak(t, resid, nrev_hz, fs, spread)
    if found is None:
        return None
    fitted_hz = [0.0] + [w / (2 * math.pi) for w in harm]
    g, se_g, f = growth_fit(t, resid, found[0], fs, fitted_hz)
    n_bins = found[1]
    level, se = line_level(t, y, f, harm, fs)
    lo, hi = amplitude_interval(level, se)
    half = _Z * se_factor() * se_g
    # the largest of n Rayleigh(se) bins stays below this in 95 % of noise-only windows
    thr = se * se_factor() * math.sqrt(-2.0 * math.log(1.0 - LEVEL ** (1.0 / n_bins)))
    return OffHarmonic(f, level, se, (float(lo), float(hi)), g, (g - half, g + half),
                       float(thr), bool(level > thr))


def judge_line(line: OffHarmonic | None, n_rev_level: float | None) -> dict | None:
    """``line.as_dict()`` plus ``grows``, ``dominant``, ``above_n_rev_db``, ``flagged``, ``cause``.

    Parameters
    ----------
    line : OffHarmonic or None
    n_rev_level : float or None
        The N/rev amplitude fitted in the same window; None (or not > 0): not judged
        against it. The line's lower bound is set against this point estimate, since a
        working controller's N/rev upper bound is the noise floor, not the level.

    Returns
    -------
    dict or None
        None for no line. ``grows``: detected and the growth's 95 % interval above 0;
        ``above_n_rev_db``: the line's 95 % lower bound over ``n_rev_level`` [dB];
        ``dominant``: detected and that above :data:`DOMINANT_DB`; ``flagged``: either;
        ``cause``: the sentence saying why, or None.
    """
    if line is None:
        return None
    out = line.as_dict()
    grows = line.detected and line.growth_ci95[0] > 0
    ratio_db = (20 * math.log10(line.level_ci95[0] / n_rev_level)
                if n_rev_level and n_rev_level > 0 and line.level_ci95[0] > 0 else None)
    dominant = bool(line.detected and ratio_db is not None and ratio_db > DOMINANT_DB)
    out.update(grows=bool(grows), dominant=dominant, above_n_rev_db=ratio_db,
               flagged=bool(grows or dominant), cause=_cause(line, grows, dominant, ratio_db))
    return out


def _cause(line: OffHarmonic, grows: bool, dominant: bool, ratio_db) -> str | None:
    parts = []
    f = line.freq_hz
    if grows:
        lo, hi = line.growth_ci95
        parts.append(f"a line at {f:.2f} Hz ({2 * math.pi * f:.1f} rad/s) grows at "
                     f"{line.growth_per_s:.3g} 1/s [{lo:.3g}, {hi:.3g}] (a loop mode "
                     "unstable or being driven)")
    if dominant:
        parts.append(f"a line at {f:.2f} Hz ({2 * math.pi * f:.1f} rad/s) is {ratio_db:.0f} dB "
                     f"above the N/rev level (its 95 % lower bound; a loop mode ringing)")
    return "; ".join(parts) or None


def step_means(series, t0: float, t1: float) -> tuple[np.ndarray, dict]:
    """``(t, {axis: y})`` of ``[t0, t1)`` at one sample per simulator step (the truth
    channel's ``points`` per step averaged; whole steps only)."""
    m = max(int(series.points), 1)
    i = np.flatnonzero((series.t >= t0) & (series.t < t1))
    if len(i) == 0:
        return np.empty(0), {}
    i0 = int(math.ceil(i[0] / m)) * m
    n = (int(i[-1]) + 1 - i0) // m
    sl = slice(i0, i0 + n * m)
    t = series.t[sl].reshape(n, m).mean(axis=1)
    return t, {ax: v[sl].reshape(n, m).mean(axis=1) for ax, v in series.y.items()}


def speed_spread(run, t0: float, t1: float) -> float:
    """Relative range ``(max - min) / median`` of RotorState's rotor speed in ``[t0, t1)``
    (0 without it)."""
    rs = run.topics.get(ROTOR) if run is not None else None
    if rs is None or "omega" not in rs.fields:
        return 0.0
    om = np.asarray(rs["omega"], float)[(rs.t >= t0) & (rs.t < t1)]
    if len(om) < 2 or not np.median(om) > 0:
        return 0.0
    return float(np.ptp(om) / np.median(om))


def window_off_harmonic(series, t0: float, t1: float, nrev_hz: float, axes,
                        n_rev: dict, run=None) -> dict:
    """The judged off-harmonic line of each axis in one window ``[t0, t1)`` [s], on step means.

    Parameters
    ----------
    series : Series
        The judged channel.
    t0, t1 : float
    nrev_hz : float
        N/rev [Hz].
    axes : iterable of str
    n_rev : dict
        {axis: N/rev level in the same window}.
    run : RunData, optional
        Its RotorState widens the guard bands by the rotor speed's range.

    Returns
    -------
    dict
        {axis: :func:`judge_line` result or None}; ``flagged`` is forced False off
        :data:`FLAG_AXES`.
    """
    t, ys = step_means(series, t0, t1)
    spread = speed_spread(run, t0, t1)
    out = {ax: judge_line(off_harmonic_line(t, ys[ax], nrev_hz, spread) if ax in ys
                          else None, n_rev.get(ax)) for ax in axes}
    for ax, e in out.items():
        if e and ax not in FLAG_AXES:     # reported, judged, not flagged (see FLAG_AXES)
            e["flagged"] = False
    return out


def flagged_axes(lines: dict) -> list[str]:
    """The axes of a window whose line is flagged."""
    return [ax for ax, e in lines.items() if e and e.get("flagged")]


def run_off_harmonic(run, judged, win, w: float, axes: dict) -> list[str]:
    """Set ``axes[ax]['off_harmonic']`` over the closed-loop run (the "after" window's start
    to the end of the data; judged against the fixed after window's N/rev level); returns the
    flagged axes. Open loop or no after window: None entries, nothing flagged."""
    if win.after is None:
        for e in axes.values():
            e["off_harmonic"] = None
        return []
    lines = window_off_harmonic(judged, win.after[0], judged.t_end, w / (2 * math.pi), axes,
                                {ax: e.get("n_rev_after") for ax, e in axes.items()}, run)
    for ax, e in axes.items():
        e["off_harmonic"] = lines[ax]
    return flagged_axes(lines)
