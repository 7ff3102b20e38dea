"""The one harmonic fit (least squares with standard errors) and its time convention.

Used by the analysis (rsra_tools.analysis), the N/rev response study
(rsra_tools.studies.nrev_response) and the blade-element ``frf`` tool (rsra_sim), so that they
agree: it lives here because rsra_sim may not import rsra_tools.

Time convention: a coefficient ``C = A e^{i phi}`` means ``y(t) ~ Re[C e^{i omega t}]`` with
``t`` the time each sample REPRESENTS (:func:`sample_times`): a mean over a step
``[t_k, t_k + dt)`` (the truth channel's step mean) is the value at ``t_k + dt/2``; a state
recorded after ``apply(k)`` is the value at ``t_k + dt``. A response ``H = C_out / amp`` to
``amp cos(omega t)`` is then the continuous-time transfer at ``omega``.

Pure numpy. Amplitudes are of ``A_k cos(k (omega t + phase0) + phi_k)``.

Standard errors
---------------
The residual of a fitted window is coloured (loop-filtered noise, the ZOH
staircase of the truth channel, unmodelled lines), so ``sigma * sqrt(2/n)``
would misstate the error. The error of a least-squares amplitude at frequency
``f`` is set by the residual's one-sided PSD ``G(f)`` near ``f``: for a window
of ``T`` seconds, ``se ~ sqrt(G(f) / T)``. Here ``G(f)`` comes from a
Hann-tapered periodogram of the residual over a band around ``f`` that leaves
out the fitted bins (where the fit has notched the residual): a local power
law is fitted to the band (log-log slope) and the bins' mean is taken after
bringing each to ``f`` along it, so a sloped PSD gives no bias. The
covariance ``sigma_eff^2 (X^T X)^-1`` with ``sigma_eff^2 = G(f) fs / 2`` is
propagated to the amplitude. For white residuals ``G = 2 sigma^2 / fs`` and
this reduces to the classical ``sigma^2 (X^T X)^-1`` (``sigma sqrt(2/n)`` for
a whole number of cycles).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

__all__ = ["HarmonicFit", "harmonic_fit", "residual_psd_near", "sample_times", "response",
           "SE_BAND_FRACTION", "SE_EXCLUDE_BINS", "SE_MIN_BINS", "SAMPLE_OFFSETS"]

#: Band half-width around a harmonic for the residual PSD, as a fraction of its frequency.
SE_BAND_FRACTION = 0.25
#: Bins (of 1/T) left out on each side of every fitted frequency (Hann main lobe + notch).
SE_EXCLUDE_BINS = 2.5
#: Fewest periodogram bins in the band (widened symmetrically up to this).
SE_MIN_BINS = 16


@dataclass
class HarmonicFit:
    """Least-squares fit ``y = dc + slope (t - t_mid) + sum_k A_k cos(k w t + phi_k)``.

    Attributes
    ----------
    amplitude : ndarray, shape (n_harmonics,) + y.shape[1:]
        ``A_k`` [unit of y].
    phase : ndarray, same shape
        ``phi_k`` [rad], in (-pi, pi].
    coef : ndarray, complex, same shape
        ``A_k exp(i phi_k)``.
    dc, slope : ndarray, shape y.shape[1:]
    rms_residual : ndarray, shape y.shape[1:]
    amplitude_se : ndarray, shape of ``amplitude``
        Standard error of ``A_k`` [unit of y] from the residual PSD near
        ``k w`` (see module docstring); NaN if it cannot be estimated.
    """
    amplitude: np.ndarray
    phase: np.ndarray
    coef: np.ndarray
    dc: np.ndarray
    slope: np.ndarray
    rms_residual: np.ndarray
    amplitude_se: np.ndarray | None = None


def residual_psd_near(resid, fs: float, f_target: float, fitted_hz: Sequence[float]):
    """Mean one-sided PSD of ``resid`` near ``f_target`` [unit^2/Hz], fitted bins excluded.

    Parameters
    ----------
    resid : ndarray, shape (n,) or (n, m)
        Fit residual on a (near) uniform grid.
    fs : float
        Sample rate [Hz].
    f_target : float
        Frequency of the harmonic [Hz].
    fitted_hz : sequence of float
        Every frequency the fit removed (0 for DC and trend) [Hz].

    Returns
    -------
    ndarray, shape resid.shape[1:]
        NaN if the band holds no usable bin.
    """
    r = np.asarray(resid, float)
    n = r.shape[0]
    win = np.hanning(n + 1)[:-1] if n > 1 else np.ones(n)  # periodic Hann
    shape = (n,) + (1,) * (r.ndim - 1)
    spec = np.fft.rfft(r * win.reshape(shape), axis=0)
    G = 2.0 * np.abs(spec) ** 2 / (fs * np.sum(win ** 2))     # one-sided density
    f = np.fft.rfftfreq(n, 1.0 / fs)
    df = fs / n
    half = max(SE_BAND_FRACTION * f_target, 0.5 * SE_MIN_BINS * df + SE_EXCLUDE_BINS * df)
    use = (np.abs(f - f_target) <= half) & (f > 0) & (f < 0.5 * fs)
    for fk in fitted_hz:
        use &= np.abs(f - fk) > SE_EXCLUDE_BINS * df
    if use.sum() < 3:
        return np.full(r.shape[1:], np.nan)
    # Local power law G ~ (f/f_target)^b: the slope from a log-log regression (a constant
    # log-bias of the periodogram does not bias b), then the mean of G brought to f_target.
    # A sloped PSD (loop-filtered noise) then neither biases the level nor needs a narrow band.
    Gu = np.maximum(G[use], np.finfo(float).tiny)
    lf = np.log(f[use] / f_target).reshape((-1,) + (1,) * (r.ndim - 1))
    lfc = lf - lf.mean()
    b = np.sum(lfc * np.log(Gu), axis=0) / np.sum(lfc ** 2)
    return np.mean(Gu * np.exp(-b * lf), axis=0)


def harmonic_fit(t, y, omega: float, harmonics: Sequence[float] = (1,), *,
                 trend: bool = True, phase0: float = 0.0, se: bool = True) -> HarmonicFit:
    """Fit DC, optional linear trend and cos/sin at exact multiples of ``omega``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], (near) uniform for the standard errors.
    y : array_like, shape (n,) or (n, m)
        Signal(s); m columns are fitted at once.
    omega : float
        Fundamental [rad/s] (for N/rev: ``N * Omega``).
    harmonics : sequence of float
        Multiples k of ``omega`` to fit.
    trend : bool
        Also fit a linear trend (absorbs slow drift, e.g. uncontrolled heave).
    phase0 : float
        Phase of the reference at ``t = 0`` [rad].
    se : bool
        Estimate ``amplitude_se`` (an FFT of the residual; off for speed). It is left
        ``None`` also when ``n`` is not larger than the parameter count plus 2.

    Returns
    -------
    HarmonicFit
        Amplitudes and phases of shape ``(len(harmonics),) + y.shape[1:]``.

    Raises
    ------
    ValueError
        If there are fewer samples than fitted parameters
        (``n < 1 + trend + 2 * len(harmonics)``).
    """
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    ks = np.asarray(harmonics, float)
    tm = 0.5 * (t[0] + t[-1]) if len(t) else 0.0
    arg = np.outer(omega * t + phase0, ks)                     # (n, K)
    cols = [np.ones_like(t)] + ([t - tm] if trend else [])
    nb = len(cols)
    X = np.column_stack(cols + [np.cos(arg), np.sin(arg)])    # (n, nb + 2K)
    if X.shape[0] < X.shape[1]:
        raise ValueError(f'{X.shape[0]} samples for {X.shape[1]} parameters')
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    K = len(ks)
    a, b = beta[nb:nb + K], beta[nb + K:]
    coef = a - 1j * b  # a cos + b sin = Re[(a - ib) e^{i arg}]
    resid = y - X @ beta
    amp = np.abs(coef)
    amp_se = None
    if se and len(t) > X.shape[1] + 2:
        fs = 1.0 / float(np.median(np.diff(t)))
        fitted = [0.0] + list(ks * omega / (2 * math.pi))
        V = np.linalg.inv(X.T @ X)                             # (p, p)
        amp_se = np.empty_like(amp)
        for i, k in enumerate(ks):
            G = residual_psd_near(resid, fs, k * omega / (2 * math.pi), fitted)
            s2 = G * fs / 2.0                                   # white-equivalent variance
            ia, ib = nb + i, nb + K + i
            with np.errstate(invalid='ignore', divide='ignore'):
                ga = np.where(amp[i] > 0, a[i] / np.where(amp[i] > 0, amp[i], 1), math.sqrt(0.5))
                gb = np.where(amp[i] > 0, b[i] / np.where(amp[i] > 0, amp[i], 1), math.sqrt(0.5))
            q = ga ** 2 * V[ia, ia] + gb ** 2 * V[ib, ib] + 2 * ga * gb * V[ia, ib]
            amp_se[i] = np.sqrt(s2 * q)
    return HarmonicFit(amp, np.angle(coef), coef, beta[0],
                       beta[1] if trend else np.zeros_like(beta[0]),
                       np.sqrt(np.mean(resid ** 2, axis=0)), amp_se)




#: What a recorded sample at step ``k`` represents -> its time offset from ``t_k`` [steps].
SAMPLE_OFFSETS = {"at_step": 0.0, "step_mean": 0.5, "after_step": 1.0}


def sample_times(t_k, dt: float, kind: str) -> np.ndarray:
    """The times that samples recorded at steps ``t_k`` represent (see the module docstring).

    Parameters
    ----------
    t_k : array_like
        Step start times [s].
    dt : float
        Step length [s].
    kind : {"at_step", "step_mean", "after_step"}
        ``at_step``: an instantaneous value at ``t_k``; ``step_mean``: the mean over
        ``[t_k, t_k + dt)``; ``after_step``: a state after the step's integration.

    Returns
    -------
    ndarray, shape of ``t_k``
        ``t_k + SAMPLE_OFFSETS[kind] * dt`` [s].

    Raises
    ------
    ValueError
        If ``kind`` is not a key of :data:`SAMPLE_OFFSETS`.
    """
    if kind not in SAMPLE_OFFSETS:
        raise ValueError(f"sample kind must be one of {', '.join(SAMPLE_OFFSETS)}, got {kind!r}")
    return np.asarray(t_k, float) + SAMPLE_OFFSETS[kind] * dt


def response(t, y, omega: float, amp: float) -> np.ndarray:
    """Complex response of ``y`` at ``omega`` to an input ``amp cos(omega t)``.

    A constant and a ramp are fitted alongside the first harmonic.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], from :func:`sample_times`.
    y : array_like, shape (n,) or (n, m)
        Output signal(s).
    omega : float
        Input frequency [rad/s].
    amp : float
        Input amplitude [unit of the input], nonzero.

    Returns
    -------
    ndarray, complex, shape y.shape[1:]
        ``C / amp`` [unit of y per unit of input], ``C`` the fitted coefficient of
        ``Re[C e^{i omega t}]``.

    Raises
    ------
    ValueError
        If ``n < 4`` (fewer samples than the fit's parameters).
    """
    return harmonic_fit(t, y, omega, (1,), trend=True, se=False).coef[0] / amp
