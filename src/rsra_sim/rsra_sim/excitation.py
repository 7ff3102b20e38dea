"""Prescribed swashplate excitation for system identification (pure numpy, deterministic).

An orthogonal multisine on every control: the frequency grid ``f_j = j / T`` (``T`` =
``period_s``) is split between two bands,

* low frequency ``low_band_hz`` (fuselage modes, SAS-controlled motion), and
* around the rotor frequency ``rotor_band_per_rev`` x Omega (regressing/advancing flap modes,
  the N/rev region the paper excited), above the low band,

and the lines of each band are dealt to the m channels in turn (channel c gets lines
``c, c + m, c + 2m, ...``), so no two channels share a frequency and their contributions to the
regression are uncorrelated over a whole period. Lines within ``harmonic_guard_hz`` of an
integer multiple of Omega are dropped: there the rotor airloads force the plant and an
excitation line would be collinear with them. Phases are Schroeder's (low crest factor), so the
signal is a pure function of the step index: the same every run.

The signal ramps in with a raised cosine over ``ramp_s`` after ``start_s``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import CONTROL_NAMES

__all__ = ["ExcitationSpec", "Excitation", "check_excitation"]


@dataclass(frozen=True)
class ExcitationSpec:
    """Excitation settings (see config/simulator.yaml ``excitation``).

    Attributes
    ----------
    enabled : bool
    start_s, ramp_s : float
        Start time and raised-cosine ramp-in duration [s].
    period_s : float
        Multisine period T [s]; line spacing 1/T [Hz].
    low_band_hz : (float, float)
        Low-frequency band [Hz].
    low_rms_rad : tuple of m floats
        RMS of each channel's low-band part [rad].
    rotor_band_per_rev : (float, float)
        Rotor band in multiples of the plant rotor speed Omega [-].
    rotor_rms_rad : tuple of m floats
        RMS of each channel's rotor-band part [rad].
    harmonic_guard_hz : float
        Lines closer than this to k Omega / 2 pi are dropped [Hz].
    """

    enabled: bool = False
    start_s: float = 0.5
    ramp_s: float = 0.5
    period_s: float = 8.0
    low_band_hz: tuple[float, float] = (0.2, 3.0)
    low_rms_rad: tuple[float, ...] = (0.002, 0.002, 0.002, 0.002)
    rotor_band_per_rev: tuple[float, float] = (0.5, 6.0)
    rotor_rms_rad: tuple[float, ...] = (0.002, 0.002, 0.002, 0.002)
    harmonic_guard_hz: float = 0.3


def _lines(band_hz, period_s: float, omega: float, guard_hz: float) -> np.ndarray:
    f_rev = omega / (2.0 * math.pi)
    j = np.arange(math.ceil(band_hz[0] * period_s - 1e-9), math.floor(band_hz[1] * period_s + 1e-9) + 1)
    f = j / period_s
    f = f[f > 0]
    k = np.round(f / f_rev)
    return f[np.abs(f - k * f_rev) >= guard_hz]


class Excitation:
    """The excitation signal of :class:`ExcitationSpec` at step ``dt`` [s] for rotor speed Omega.

    Parameters
    ----------
    spec : ExcitationSpec
    dt : float
        Step [s].
    omega : float
        Plant rotor speed [rad/s] (places the rotor band and the harmonic guard).

    Attributes
    ----------
    freqs_hz : list of ndarray
        Lines of each channel [Hz].
    amps_rad : list of ndarray
        Amplitude of each line [rad].

    Raises
    ------
    ValueError
        A band that holds fewer lines than channels.
    """

    def __init__(self, spec: ExcitationSpec, dt: float, omega: float):
        self.spec = spec
        self.dt = float(dt)
        self.m = len(spec.low_rms_rad)
        self.freqs_hz, self.amps_rad, self.phases = [], [], []
        bands: list[tuple[np.ndarray, tuple]] = []
        for band, rms, key in ((spec.low_band_hz, spec.low_rms_rad, "low_band_hz"),
                               ((spec.rotor_band_per_rev[0] * omega / (2 * math.pi),
                                 spec.rotor_band_per_rev[1] * omega / (2 * math.pi)),
                                spec.rotor_rms_rad, "rotor_band_per_rev")):
            f = _lines(band, spec.period_s, omega, spec.harmonic_guard_hz)
            if bands:   # a line belongs to one band only (so to one channel)
                f = f[f > spec.low_band_hz[1] + 0.5 / spec.period_s]
            if any(r > 0 for r in rms) and f.size < self.m:
                raise ValueError(f"excitation.{key}: {f.size} usable lines for {self.m} channels "
                                 "(widen the band or lengthen period_s)")
            bands.append((f, rms))
        for c in range(self.m):
            fs, amps = [], []
            for f, rms in bands:
                fc = f[c::self.m]
                if rms[c] > 0 and fc.size:
                    fs.append(fc)
                    amps.append(np.full(fc.size, rms[c] * math.sqrt(2.0 / fc.size)))
            fc = np.concatenate(fs) if fs else np.zeros(0)
            n = fc.size
            # Schroeder phases: phi_i = -pi i (i - 1) / n
            i = np.arange(1, n + 1)
            self.freqs_hz.append(fc)
            self.amps_rad.append(np.concatenate(amps) if amps else np.zeros(0))
            self.phases.append(-math.pi * i * (i - 1) / max(n, 1))
        self._w = [2 * math.pi * f for f in self.freqs_hz]
        self._out = np.zeros(self.m)

    def value(self, k: int) -> np.ndarray:
        """Excitation increments held over step ``k``.

        Parameters
        ----------
        k : int
            Step index (time ``k dt``).

        Returns
        -------
        ndarray, shape (m,)
            [rad]; zero when disabled or before ``start_s``, raised-cosine ramp over
            ``ramp_s``. A reused buffer: copy to keep it.
        """
        t = k * self.dt
        s = self.spec
        out = self._out
        if not s.enabled or t < s.start_s:
            out[:] = 0.0
            return out
        ramp = 1.0 if t >= s.start_s + s.ramp_s or s.ramp_s == 0 else \
            0.5 * (1.0 - math.cos(math.pi * (t - s.start_s) / s.ramp_s))
        tt = t - s.start_s
        for c in range(self.m):
            out[c] = ramp * float(np.dot(self.amps_rad[c], np.sin(self._w[c] * tt + self.phases[c])))
        return out

    def signal(self, n_steps: int) -> np.ndarray:
        """The first ``n_steps`` values.

        Parameters
        ----------
        n_steps : int

        Returns
        -------
        ndarray, shape (n_steps, m)
            [rad], a new array.
        """
        return np.array([self.value(k).copy() for k in range(n_steps)])

    def peak_and_rate(self) -> tuple[np.ndarray, np.ndarray]:
        """Peak value and peak slew per channel over one period after the ramp.

        Returns
        -------
        peak : ndarray, shape (m,)
            Largest ``|value|`` [rad].
        rate : ndarray, shape (m,)
            Largest step-to-step change / dt [rad/s].
        """
        s = self.spec
        k0 = int(math.ceil((s.start_s + s.ramp_s) / self.dt))
        n = int(math.ceil(s.period_s / self.dt)) + 1
        sig = np.array([self.value(k0 + k).copy() for k in range(n)])
        return np.abs(sig).max(axis=0), np.abs(np.diff(sig, axis=0)).max(axis=0) / self.dt


def check_excitation(spec: ExcitationSpec, dt: float, omega: float, authority_rad, rate_limit_rad_s,
                     control_names=CONTROL_NAMES) -> Excitation:
    """Build the excitation and check it against the actuation limits.

    The excitation may use at most half of each channel's authority and rate limit, so the
    SAS keeps the other half and the applied input stays the commanded one (an
    identification needs an unclipped input).

    Parameters
    ----------
    spec : ExcitationSpec
    dt : float
        Step [s].
    omega : float
        Plant rotor speed [rad/s].
    authority_rad, rate_limit_rad_s : sequence of float
        Actuation limits per control [rad, rad/s].
    control_names : sequence of str
        Names used in the messages.

    Returns
    -------
    Excitation

    Raises
    ------
    ConfigError
        Naming the ``excitation`` key to change, if the rotor band reaches the Nyquist
        frequency, a band holds fewer lines than channels, or a channel's peak exceeds
        half its authority or its slew half its rate limit.
    """
    from rsra_common.config import ConfigError
    p = "excitation"
    if spec.rotor_band_per_rev[1] * omega / (2 * math.pi) >= 0.5 / dt:
        raise ConfigError(f"{p}.rotor_band_per_rev",
                          f"reaches the Nyquist frequency {0.5 / dt:g} Hz at Omega = {omega:g} rad/s")
    try:
        exc = Excitation(spec, dt, omega)
    except ValueError as err:
        raise ConfigError(p, str(err)) from None
    peak, slew = exc.peak_and_rate()
    for i, c in enumerate(control_names):
        if peak[i] > 0.5 * authority_rad[i]:
            raise ConfigError(f"{p}.low_rms_rad.{c}",
                              f"excitation peak {peak[i]:.4g} rad exceeds half of "
                              f"actuation.authority_rad.{c} ({authority_rad[i]:g})")
        if slew[i] > 0.5 * rate_limit_rad_s[i]:
            raise ConfigError(f"{p}.rotor_rms_rad.{c}",
                              f"excitation rate {slew[i]:.4g} rad/s exceeds half of "
                              f"actuation.rate_limit_rad_s.{c} ({rate_limit_rad_s[i]:g})")
    return exc
