"""The supervision every vibration controller (FS-LQR, HHC) runs its law under (pure numpy).

One implementation of what a HIL rig needs around a control law, so both controllers switch,
fade, limit and trip the same way:

* **Switching.** The output is on when ``enabled`` and ``t >= switch_on_time_s``; every change
  of the target (on, off, stale, azimuth fault) is a linear fade over ``fade_time_s``
  (:func:`faded`), so switching injects no step.
* **Watchdog.** Inputs are judged by their stamps, not by arrival: an input older than
  ``stale_after_periods`` control periods trips it (``stale``, counted once per episode). A
  non-finite input never refreshes the stamps and is counted.
* **Limits.** Per-channel rate limit [rad/s] then authority limit [rad] (the compiled
  :func:`~.kernels.limit_output`); channels not in ``outputs`` are held at zero.
* **Azimuth** (:class:`AzimuthCheck`). A missing azimuth, a backward or zero step, or a step
  outside 0.5..1.5 x the nominal increment ``Omega T`` is a fault (counted by kind).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .kernels import limit_output

__all__ = ["StepResult", "Supervisor", "AzimuthCheck", "faded"]


def faded(fade: float, target: float, period_s: float, fade_time_s: float) -> float:
    """One control period of the linear output fade toward ``target``.

    Parameters
    ----------
    fade : float
        Current fade factor in [0, 1].
    target : float
        0 (fade out) or 1 (fade in).
    period_s : float
        Control period [s].
    fade_time_s : float
        Duration of a full fade [s]; <= 0 switches at once.

    Returns
    -------
    float
        ``fade`` moved by ``period_s / fade_time_s`` toward ``target``, not past it.
    """
    if fade_time_s <= 0.0:
        return target
    if fade < target:
        return min(target, fade + period_s / fade_time_s)
    if fade > target:
        return max(target, fade - period_s / fade_time_s)
    return fade


@dataclass
class StepResult:
    """One controller step. Arrays are reused between steps: copy to keep them.

    Attributes
    ----------
    u : ndarray, shape (m,)
        Commanded increments [rad].
    fade : float
        Output fade factor in [0, 1].
    switched_on : bool
        Enabled and past the switch-on time.
    active : bool
        Output target is on (switched on, inputs fresh, no azimuth fault).
    saturated, rate_limited : bool
        A channel hit its authority or rate limit this step.
    stale : bool
        The watchdog found an input too old.
    nonfinite_input : bool
        An input held NaN or inf (it was not used).
    compute_time_us : float
        Wall time of the step [us].
    filter_states : ndarray
        The law's states (FS-LQR filters; HHC harmonics).
    azimuth_fault : bool
        The azimuth increment was refused (:class:`AzimuthCheck`).
    """

    u: np.ndarray              # commanded increments [rad], shape (m,)
    fade: float                # output fade factor 0..1
    switched_on: bool          # enabled and past the switch-on time
    active: bool               # output target is on (switched on and inputs fresh)
    saturated: bool
    rate_limited: bool
    stale: bool
    nonfinite_input: bool
    compute_time_us: float
    filter_states: np.ndarray  # the law's states (FS-LQR filters; HHC harmonics)
    azimuth_fault: bool = False


class AzimuthCheck:
    """Checked blade-1 azimuth increments.

    Parameters
    ----------
    dpsi_nominal : float
        Design increment per control period ``Omega T`` [rad].
    """

    def __init__(self, dpsi_nominal: float):
        self.dpsi_nominal = float(dpsi_nominal)
        self._psi_prev = math.nan
        self.backward_events = 0
        self.missing_events = 0
        self.jump_events = 0

    def step(self, azimuth: float) -> float | None:
        """Check one blade-1 azimuth sample and return its increment.

        A missing (non-finite) sample keeps the last good one as reference; a backward, zero
        or jumping increment (outside ``0.5..1.5 x dpsi_nominal``) is counted and the new
        sample becomes the reference.

        Parameters
        ----------
        azimuth : float
            Blade-1 azimuth [rad], any branch (the increment is wrapped to [-pi, pi]).

        Returns
        -------
        float or None
            The increment since the last finite sample [rad], in
            ``[0.5, 1.5] x dpsi_nominal``; None on a fault or on the first sample.
        """
        prev = self._psi_prev
        if not math.isfinite(azimuth):
            self.missing_events += 1
            return None
        self._psi_prev = azimuth
        if not math.isfinite(prev):
            return None          # first sample: nothing to difference yet
        d = math.remainder(azimuth - prev, 2.0 * math.pi)   # wrapped to [-pi, pi]
        if d <= 0.0:
            self.backward_events += 1
            return None
        if not 0.5 * self.dpsi_nominal <= d <= 1.5 * self.dpsi_nominal:
            self.jump_events += 1
            return None
        return d


class Supervisor:
    """Switching, fade, stamp watchdog and output limits around a law's raw output.

    Per step: :meth:`watch` (stamps -> stale), :meth:`switched_on`, :meth:`rising` (reset the
    law on switch-on / resume), the law writes :attr:`u_raw`, then :meth:`finish` (fade and
    limits into :attr:`u`).

    Parameters
    ----------
    control_names : tuple of str
        The full command vector (m,).
    settings
        Any settings with ``outputs``, ``authority_rad``, ``rate_limit_rad_s``,
        ``stale_after_periods``, ``enabled``, ``switch_on_time_s``, ``fade_time_s``.
    period_s : float
        Control period [s].
    inputs : tuple of str
        Names of the stamped inputs the watchdog knows.
    """

    def __init__(self, control_names, settings, period_s: float, inputs=("accel", "rotor")):
        self.control_names = tuple(control_names)
        self.period_s = float(period_s)
        m = len(self.control_names)
        self._out_mask = np.zeros(m)
        self._authority = np.zeros(m)
        self._rate_step = np.zeros(m)
        self.configure(settings)
        self.u_raw = np.zeros(m)       # law output before fade, held over invalid steps
        self.u = np.zeros(m)           # last output after fade and limits
        self.fade = 0.0
        self._was_active = False
        self._last_valid = {name: -math.inf for name in inputs}
        self._stale = True   # no input yet; the first fresh one is not a "recovery"
        self._after_outage = False
        self.stale_events = 0
        self.nonfinite_events = 0

    @property
    def out_mask(self) -> np.ndarray:
        """1.0 for the channels in ``outputs``, else 0.0, shape (m,)."""
        return self._out_mask

    def configure(self, settings) -> None:
        """Apply run-time settings: outputs and limits (switching and watchdog are read per step).

        Parameters
        ----------
        settings : object
            With ``outputs``, ``authority_rad`` (m,) [rad] and ``rate_limit_rad_s`` (m,)
            [rad/s].

        Raises
        ------
        ValueError
            If a limit cannot be broadcast to m entries.
        """
        self.settings = settings
        self._out_mask[:] = [c in settings.outputs for c in self.control_names]
        self._authority[:] = settings.authority_rad
        self._rate_step[:] = np.asarray(settings.rate_limit_rad_s) * self.period_s

    def watch(self, t: float, finite: bool, stamps: Mapping[str, float]) -> bool:
        """Judge the inputs by their stamps; refresh the stamps if the inputs are finite.

        Parameters
        ----------
        t : float
            Sim time of this step [s].
        finite : bool
            Whether every input is finite; if not, the stamps are not refreshed and the
            non-finite event is counted.
        stamps : Mapping of str to float
            Stamp [s] of each watched input (names given to the constructor as ``inputs``).

        Returns
        -------
        bool
            True when any watched input is older than ``stale_after_periods`` periods (a
            new stale episode is counted once).

        Raises
        ------
        KeyError
            If ``finite`` is False and ``stamps`` names an input never seen before (one
            not given to the constructor is added by a finite call).
        ValueError
            If ``stamps`` is empty.
        """
        limit = self.settings.stale_after_periods * self.period_s + 1e-9 * self.period_s
        last = self._last_valid
        if finite:
            for name, stamp in stamps.items():
                last[name] = stamp
        else:
            self.nonfinite_events += 1
        stale = max([t - last[name] for name in stamps]) > limit
        if stale and not self._stale:
            self.stale_events += 1
        self._stale = stale
        return stale

    def outage(self) -> None:
        """Take the output as faded out after an input outage longer than a fade.

        Commands could not have reached the plant, so the output fades back in from the next
        step, and the outage is counted as one stale episode. The law keeps its state (no
        reset), so it re-locks.
        """
        self.fade = 0.0
        self._after_outage = True           # this step's output is still faded out
        if not self._stale:
            self.stale_events += 1
        self._stale = True

    def switched_on(self, t: float) -> bool:
        """Whether the output is switched on at ``t``: enabled and ``t >= switch_on_time_s``.

        Parameters
        ----------
        t : float
            Sim time [s] (a tolerance of 1e-9 periods is allowed).

        Returns
        -------
        bool
        """
        s = self.settings
        return s.enabled and t >= s.switch_on_time_s - 1e-9 * self.period_s

    def rising(self, active: bool) -> bool:
        """Whether the output target turns on at this step (the law is reset there).

        Parameters
        ----------
        active : bool
            This step's output target.

        Returns
        -------
        bool
            ``active`` and not active at the previous :meth:`finish`.
        """
        return active and not self._was_active

    def finish(self, active: bool) -> tuple[bool, bool]:
        """Fade toward the target and limit :attr:`u_raw` into :attr:`u`.

        Parameters
        ----------
        active : bool
            This step's output target.

        Returns
        -------
        rate_limited, saturated : bool
            Whether any channel hit its rate or authority limit.
        """
        self._was_active = active
        if self._after_outage:
            self._after_outage = False      # faded out on this step, in from the next
        else:
            self.fade = faded(self.fade, 1.0 if active else 0.0, self.period_s,
                              self.settings.fade_time_s)
        if self.fade == 0.0:
            self.u_raw[:] = 0.0  # faded out: nothing held over to the next switch-on
        # u_new = clip(u_prev + clip(fade * mask * u_raw - u_prev, +-rate T), +-authority)
        return limit_output(self.u_raw, self._out_mask, self.fade, self._rate_step,
                            self._authority, self.u)


class SupervisedCounters:
    """The counters a controller's status message reports, read from its ``supervisor``
    (:class:`Supervisor`) and ``_azimuth`` (:class:`AzimuthCheck`): one copy for the FS-LQR
    and the HHC."""

    supervisor: Supervisor
    _azimuth: AzimuthCheck

    @property
    def fade(self) -> float:
        return self.supervisor.fade

    @property
    def stale_events(self) -> int:
        return self.supervisor.stale_events

    @property
    def nonfinite_events(self) -> int:
        return self.supervisor.nonfinite_events

    @property
    def azimuth_backward_events(self) -> int:
        return self._azimuth.backward_events

    @property
    def azimuth_missing_events(self) -> int:
        return self._azimuth.missing_events

    @property
    def azimuth_jump_events(self) -> int:
        return self._azimuth.jump_events
