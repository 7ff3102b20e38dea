"""95 % confidence intervals of harmonic amplitudes and of attenuations (pure numpy/scipy).

Amplitude
---------
A fitted N/rev coefficient is complex Gaussian about the true one with standard deviation
``se`` per quadrature component, so the fitted amplitude ``r`` is Rice distributed with
parameters (true amplitude ``nu``, ``se``); at small SNR it is biased up (pure noise gives
``r ~ 1.25 se``). The interval is the central Neyman construction on that distribution::

    nu_lo: F_rice(r; nu_lo, se) = 0.975   (0 when even F_rice(r; 0, se) <= 0.975)
    nu_hi: F_rice(r; nu_hi, se) = 0.025

which covers the true amplitude in 95 % of windows at every SNR. ``se`` is itself estimated
(from the residual PSD, :mod:`.harmonics`) with a relative scatter of about ``1/sqrt(2 dof)``;
it is widened by the Student factor of the estimate's degrees of freedom
(:data:`SE_DOF`, measured by Monte Carlo) so that the coverage stays 95 %.

Attenuation
-----------
``att = 20 log10(before / after)``. The before window's part of the uncertainty is
``s_b = 20/ln 10 * se_b / before`` [dB] (Gaussian in dB at the SNR a before window has); the
after window's is the Rice interval above in dB. The two are combined in quadrature about
the point estimate on each side. When the after level's interval reaches zero, the
attenuation is only bounded from below: ``[lo, None]``, ``bound = "lower_95"`` ("≥ lo dB at
95 %"); otherwise ``bound = "two_sided"``. The coverage of the procedure is validated by
Monte Carlo through :func:`~.harmonics.harmonic_fit` across SNR 0–10 se, white and
coloured noise (tests/test_bounds.py).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import special, stats

__all__ = ["LEVEL", "SE_DOF", "se_factor", "rice_cdf", "amplitude_interval",
           "attenuation_interval"]

LEVEL = 0.95
#: Effective degrees of freedom of the fit's standard-error estimate (the residual PSD over
#: the band of :data:`~.harmonics.SE_MIN_BINS`-plus Hann bins; Monte Carlo: its relative
#: scatter 1/sqrt(2 dof) is about 15 %).
SE_DOF = 15
_DB = 20.0 / math.log(10.0)
#: Amplitudes or SNRs above this many se use the Gaussian limit of the Rice law.
RICE_GAUSSIAN_ABOVE = 30.0


#: The power constraint: the null outcome's 5 % quantile in units of its se, of a Rayleigh
#: variable: sqrt(-2 ln 0.95) = 0.32 (a -1 sigma constraint, 0.59, over-covers to 97.3 %
#: at SNR 2 against the 93-97 % asked of the intervals).
POWER_CONSTRAINT = math.sqrt(-2.0 * math.log(0.95))


def se_factor(level: float = LEVEL, dof: float = SE_DOF) -> float:
    """Student widening of an estimated standard error: ``t_dof(q) / z(q)``, ``q = (1 + level)/2``.

    Parameters
    ----------
    level : float
        Two-sided confidence level in (0, 1).
    dof : float
        Degrees of freedom of the se estimate (> 0).

    Returns
    -------
    float
        The factor (> 1) by which the se is multiplied; NaN for a level or dof outside
        their ranges (scipy's quantiles).
    """
    q = 0.5 * (1.0 + level)
    return float(stats.t.ppf(q, dof) / stats.norm.ppf(q))


def rice_cdf(r, nu, se):
    """``P(R <= r)`` of a Rice variable of amplitude ``nu`` and per-component deviation ``se``.

    ``1 - Q_1(nu/se, r/se)`` (Marcum Q as the non-central chi-square with 2 dof); above
    :data:`RICE_GAUSSIAN_ABOVE` se the Gaussian limit (mean ``nu + se^2/(2 nu)``, sd ``se``).

    Parameters
    ----------
    r : array_like
        Amplitude at which the CDF is taken [unit of the signal].
    nu : array_like
        Rice amplitude parameter (true amplitude), >= 0.
    se : array_like
        Standard deviation per quadrature component, > 0.

    Returns
    -------
    ndarray, the broadcast shape of the inputs
    """
    r, nu, se = np.broadcast_arrays(np.asarray(r, float), np.asarray(nu, float),
                                    np.asarray(se, float))
    b, q = nu / se, r / se
    # chndtr's series costs ~b^2 terms: far above the noise the Rice law is Gaussian,
    # mean nu + se^2 / (2 nu) and sd se (error O(1/b) of a se in its quantiles)
    far = np.maximum(b, q) > RICE_GAUSSIAN_ABOVE
    out = np.empty(r.shape)
    near = ~far
    out[near] = special.chndtr(np.square(q[near]), 2.0, np.square(b[near]))
    if far.any():
        bf = b[far]
        mean = bf + 0.5 / np.where(bf > 0, bf, np.inf)
        out[far] = special.ndtr(q[far] - mean)
    return out


def _solve_nu(r, se, p, iters: int = 60):
    """``nu`` with ``rice_cdf(r, nu, se) = p`` (vectorised bisection; F falls with nu)."""
    lo = np.zeros_like(r)
    hi = r + 12.0 * se
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        above = rice_cdf(r, mid, se) > p
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    return 0.5 * (lo + hi)


def amplitude_interval(r, se, level: float = LEVEL, widen: bool = True):
    """95 % Neyman interval ``(lo, hi)`` of the true amplitude from a fitted ``r`` and ``se``.

    Arrays broadcast. The upper limit is power-constrained: it is taken no lower than the
    one of the null outcome at :data:`POWER_CONSTRAINT` se (module docstring).

    Parameters
    ----------
    r : array_like
        Fitted amplitude(s) [unit of the signal], >= 0.
    se : array_like
        Their standard error(s) per quadrature component, > 0.
    level : float
        Two-sided confidence level.
    widen : bool
        Multiply ``se`` by :func:`se_factor` (``se`` estimated from the data).

    Returns
    -------
    lo, hi : ndarray, the broadcast shape
        Bounds [unit of the signal]; ``lo`` is 0 where the data cannot tell the
        amplitude from zero.
    """
    r = np.asarray(r, float)
    se = np.asarray(se, float) * (se_factor(level) if widen else 1.0)
    r, se = np.broadcast_arrays(r, se)
    a = 0.5 * (1.0 - level)
    # A fit far below the noise has a Neyman upper limit that shrinks to 0 with r (below the
    # nu = 0 quantile it is empty), which would bound the attenuation by hundreds of dB. The
    # upper limit is taken no lower than the one the null's -1 sigma outcome gives
    # (power-constrained: conservative in 5 % of null outcomes, coverage kept in 93-97 %).
    hi = _solve_nu(np.maximum(r, se * POWER_CONSTRAINT), se, a)
    resolved = rice_cdf(r, 0.0, se) > 1.0 - a
    lo = np.where(resolved, _solve_nu(r, se, 1.0 - a), 0.0)
    return lo, hi


def attenuation_interval(before, se_before, after, se_after, level: float = LEVEL):
    """Point estimate and 95 % interval of the attenuation ``20 log10(before / after)`` [dB].

    Parameters
    ----------
    before, se_before : float or array_like
        Before-window amplitude and its standard error [unit of the signal], > 0.
    after, se_after : float or array_like
        After-window amplitude and its standard error.
    level : float
        Confidence level.

    Returns
    -------
    att_db : float or ndarray
        The point estimate [dB].
    lo_db : float or ndarray
        Lower bound [dB].
    hi_db : float, None or ndarray
        Upper bound [dB]; None (scalar) or NaN (array) where only a lower bound exists.
    bound : str or ndarray of str
        ``"two_sided"``, or ``"lower_95"`` where the after level's interval reaches zero.

    Notes
    -----
    Nothing is validated: zero or negative inputs give inf or NaN entries (and numpy
    warnings are suppressed).
    """
    b, sb = np.asarray(before, float), np.asarray(se_before, float)
    a, sa = np.asarray(after, float), np.asarray(se_after, float)
    scalar = b.ndim == 0 and a.ndim == 0
    lo_a, hi_a = amplitude_interval(a, sa, level)
    z = stats.norm.ppf(0.5 * (1.0 + level)) * se_factor(level)
    s_b = z * _DB * sb / b
    with np.errstate(divide="ignore", invalid="ignore"):
        att = _DB * np.log(b / a)
        d_lo = att - _DB * np.log(b / hi_a)              # after's part, lower side [dB]
        d_hi = _DB * np.log(b / lo_a) - att               # after's part, upper side
        lo = att - np.hypot(d_lo, s_b)
        one_sided = ~(lo_a > 0)
        hi = np.where(one_sided, np.nan, att + np.hypot(d_hi, s_b))
        # with no resolved after level the point estimate is noise: bound from hi_a alone
        lo = np.where(one_sided, _DB * np.log(b / hi_a) - s_b, lo)
    bound = np.where(one_sided, "lower_95", "two_sided")
    if scalar:
        hv = float(hi)
        return (float(att), float(lo), None if math.isnan(hv) else hv, str(bound))
    return att, lo, hi, bound
