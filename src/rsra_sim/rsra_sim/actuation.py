"""Swashplate command mixing: trim + per-source increments, staleness policy, actuator lag,
rate and authority limits. All angles rad, rates rad/s.

Per source (``sas``, ``vibration_controller``, ...): a finite command received at step k is
its new value. A source whose last valid command is older than ``stale_after_steps`` steps, or
whose latest command is non-finite, is not applied: its last valid value decays to zero as
``exp(-t / stale_decay_time_s)``; each such event is counted. A source that never delivered
contributes zero and is not counted as stale. Until it goes stale, a step without a new
command holds the last one (``missed_command: hold``) or, with ``advance_nrev``, applies the
vibration controller's last command with its N/rev part advanced in phase by ``N Omega dt``
per missed step instead of standing still (:class:`rsra_sim.link.HeldPredictor`), for up to
``advance_nrev_max_steps`` (default ``stale_after_steps``) before it goes stale; its stale
fade then fades that advanced command (the N/rev phase still moving on), and a late command
(a stalled node's backlog) has its N/rev part moved on by the steps it is late.

Order per step: sum -> optional first-order lag -> optional servo -> rate limit -> authority
(trim +/- authority).

Servo (``actuation.servo``, off by default: the paper assumed perfect actuators): per channel a
second-order position servo ``y'' = wn^2 (c - y) - 2 zeta wn y'`` of the commanded position c,
advanced exactly (zero-order hold of c over the step, one 2x2 transition per channel), with

* deadband ``d`` [rad]: the servo does not react to a command error ``|c - y| <= d``; beyond
  it the effective command is ``y + (c - y) - sign(c - y) d`` (held over the step);
* servo rate limit [rad/s]: the servo velocity is clipped and the position step is at most
  ``rate dt``;
* hysteresis (mechanical backlash of total width ``h`` [rad]) between the servo and the
  swashplate: the output follows the servo only once the play is taken up, so it lags by
  ``h/2`` after every reversal.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import math

import numpy as np
import scipy.linalg

from .link import LinkSpec

__all__ = ["ActuationSpec", "Actuation", "ServoSpec", "Servo"]


@dataclass(frozen=True)
class ServoSpec:
    """Per-channel servo parameters (tuples in control order).

    Attributes
    ----------
    natural_frequency_hz : tuple of float     wn / 2 pi [Hz] (below the Nyquist frequency)
    damping : tuple of float                  zeta [-]
    rate_limit_rad_s : tuple of float         servo velocity limit [rad/s]
    hysteresis_rad : tuple of float           backlash width [rad] (0 = none)
    deadband_rad : tuple of float             command deadband [rad] (0 = none)
    """

    natural_frequency_hz: tuple[float, ...]
    damping: tuple[float, ...]
    rate_limit_rad_s: tuple[float, ...]
    hysteresis_rad: tuple[float, ...]
    deadband_rad: tuple[float, ...]


class Servo:
    """Second-order servos with rate limit, deadband and backlash; exact ZOH per step.

    Parameters
    ----------
    spec : ServoSpec
        Per-channel natural frequency [Hz], damping, rate limit [rad/s], hysteresis and
        deadband [rad].
    dt : float
        Step [s].
    y0 : sequence of float (m,)
        Initial positions [rad] (:meth:`reset`).
    """

    def __init__(self, spec: ServoSpec, dt: float, y0: np.ndarray):
        self.spec = spec
        self.dt = float(dt)
        m = len(spec.natural_frequency_hz)
        self._ad = []
        for i in range(m):
            wn = 2.0 * math.pi * spec.natural_frequency_hz[i]
            z = spec.damping[i]
            M = np.zeros((3, 3))
            M[0, 1] = 1.0
            M[1, 0] = -wn * wn
            M[1, 1] = -2.0 * z * wn
            M[1, 2] = wn * wn
            E = scipy.linalg.expm(M * self.dt)
            self._ad.append(tuple(float(v) for v in E[:2, :].ravel()))
        self._rate = list(spec.rate_limit_rad_s)
        self._half_h = [0.5 * h for h in spec.hysteresis_rad]
        self._db = list(spec.deadband_rad)
        self.reset(y0)

    def reset(self, y0) -> None:
        """Servos at rest at ``y0``, backlash centred.

        Parameters
        ----------
        y0 : sequence of float (m,)
            Positions [rad] of the servos and of the swashplate side.
        """
        self.y = [float(v) for v in y0]     # servo positions [rad]
        self.v = [0.0] * len(self.y)        # servo velocities [rad/s]
        self.out = list(self.y)             # swashplate side of the backlash [rad]

    def step(self, cmd: list) -> list:
        """Advance one step (ZOH, deadband, rate limit, backlash) with ``cmd`` held.

        Parameters
        ----------
        cmd : list of float (m,)
            Commanded positions [rad].

        Returns
        -------
        list of float (m,)
            The swashplate-side outputs [rad] (the servo's own list, updated in place).
        """
        for i, c in enumerate(cmd):
            y, v = self.y[i], self.v[i]
            e = c - y
            d = self._db[i]
            if d > 0.0:
                e = 0.0 if abs(e) <= d else (e - d if e > 0.0 else e + d)
            ce = y + e
            a = self._ad[i]
            y_new = a[0] * y + a[1] * v + a[2] * ce
            v_new = a[3] * y + a[4] * v + a[5] * ce
            lim = self._rate[i]
            if v_new > lim:
                v_new = lim
            elif v_new < -lim:
                v_new = -lim
            dy = lim * self.dt
            if y_new - y > dy:
                y_new = y + dy
            elif y - y_new > dy:
                y_new = y - dy
            self.y[i], self.v[i] = y_new, v_new
            hh = self._half_h[i]
            o = self.out[i]
            if y_new - o > hh:
                o = y_new - hh
            elif o - y_new > hh:
                o = y_new + hh
            self.out[i] = o
        return self.out


@dataclass(frozen=True)
class ActuationSpec:
    """Actuation settings; per-channel tuples in control order [B1s, theta_C, A1s, theta_TR].

    Attributes
    ----------
    trim_rad, authority_rad, rate_limit_rad_s : tuple of m floats
    lag_enabled : bool
    lag_time_constant_s : float
    sources : tuple of str
    stale_after_steps : int
    stale_decay_time_s : float
    servo : ServoSpec or None
    link : rsra_sim.link.LinkSpec or None   (applied by rsra_sim.link.CommandPath, not here)
    missed_command : str                    (idem)
    """

    trim_rad: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0)
    authority_rad: tuple[float, ...] = (0.1, 0.1, 0.1, 0.1)
    rate_limit_rad_s: tuple[float, ...] = (2.0, 2.0, 2.0, 2.0)
    lag_enabled: bool = False
    lag_time_constant_s: float = 0.02
    sources: tuple[str, ...] = ("sas", "vibration_controller")
    stale_after_steps: int = 5
    stale_decay_time_s: float = 0.05
    servo: ServoSpec | None = None
    #: the modelled link on the command path (None: perfect)
    link: LinkSpec | None = None
    #: what a step without a new command applies: "hold" or "advance_nrev" (rsra_sim.link)
    missed_command: str = "hold"
    #: the command answering step k is applied from step k + pipeline_steps (rsra_sim.link)
    pipeline_steps: int = 0
    #: advance_nrev: missed steps the vibration controller's command is advanced for before
    #: it goes stale (0: stale_after_steps, as every source)
    advance_nrev_max_steps: int = 0


class _Source:
    __slots__ = ("value_l", "last_k", "decaying", "stale_events", "nonfinite_events", "received",
                 "fade")

    def __init__(self, m: int):
        self.reset(m)

    def reset(self, m: int) -> None:
        """Back to no command received (value 0 in ``m`` channels, counters 0)."""
        self.value_l = [0.0] * m
        self.last_k = -1
        self.decaying = False
        self.fade = 1.0     # advance_nrev: the stale fade's factor on the advanced command
        self.stale_events = 0
        self.nonfinite_events = 0
        self.received = 0


class Actuation:
    """Stateful mixer at step ``dt`` [s]. :meth:`mix` returns the applied u (preallocated).

    Parameters
    ----------
    spec : ActuationSpec
    dt : float
        Step [s].
    omega_nrev_rad_s : float
        N/rev frequency [rad/s] along which ``missed_command: advance_nrev`` advances a
        missed vibration-controller command.

    Attributes
    ----------
    saturated, rate_limited : ndarray of bool, shape (m,)
        Flags of the last :meth:`mix`.
    unknown_source_events : int
    """

    def __init__(self, spec: ActuationSpec, dt: float, omega_nrev_rad_s: float = 0.0):
        self.spec = spec
        self.dt = float(dt)
        m = len(spec.trim_rad)
        self.m = m
        self.trim = np.asarray(spec.trim_rad, float)
        self.lo = self.trim - np.asarray(spec.authority_rad, float)
        self.hi = self.trim + np.asarray(spec.authority_rad, float)
        self.max_du = np.asarray(spec.rate_limit_rad_s, float) * self.dt
        self.decay = float(np.exp(-self.dt / spec.stale_decay_time_s))
        self.lag_alpha = (1.0 - float(np.exp(-self.dt / spec.lag_time_constant_s))
                          if spec.lag_enabled else 1.0)
        self.sources = {s: _Source(m) for s in spec.sources}
        # missed_command advance_nrev: the N/rev part of the vibration controller's missed
        # commands advanced in phase until the source goes stale (the SAS's are held)
        self.predictor = None
        self.predict_sources = ("vibration_controller",)
        # missed steps after which a source goes stale
        self.stale_after = {s: spec.stale_after_steps for s in spec.sources}
        if spec.missed_command == "advance_nrev":
            from .link import HeldPredictor
            horizon = spec.advance_nrev_max_steps or spec.stale_after_steps
            self.predictor = HeldPredictor(omega_nrev_rad_s, self.dt, horizon)
            for s in self.predict_sources:
                if s in self.stale_after:
                    self.stale_after[s] = horizon
        self.servo = Servo(spec.servo, self.dt, self.trim) if spec.servo is not None else None
        self.u = np.zeros(m)
        self._y = np.zeros(m)
        self._sum = np.zeros(m)
        self._du = np.zeros(m)
        self.saturated = np.zeros(m, dtype=bool)
        self.rate_limited = np.zeros(m, dtype=bool)
        self.unknown_source_events = 0
        self.reset()

    def reset(self) -> None:
        """Back to trim: sources, predictor, lag, servo, limit flags and counters cleared."""
        for s in self.sources.values():
            s.reset(self.m)
        if self.predictor is not None:
            self.predictor.reset()
        self.u[:] = self.trim
        self._y[:] = self.trim
        if self.servo is not None:
            self.servo.reset(self.trim)
        self._trim_l = self.trim.tolist()
        self._y_l = self.trim.tolist()
        self._u_l = self.trim.tolist()
        self._rl_l = [False] * self.m
        self._sat_l = [False] * self.m
        self._max_du_l = self.max_du.tolist()
        self._lo_l = self.lo.tolist()
        self._hi_l = self.hi.tolist()
        self.saturated[:] = False
        self.rate_limited[:] = False
        self.unknown_source_events = 0

    def counters(self) -> dict:
        """Event counters per source plus ``unknown_source``."""
        out: dict[str, object] = {name: {"stale_events": s.stale_events, "nonfinite_events": s.nonfinite_events,
                      "received": s.received, "decaying": s.decaying}
               for name, s in self.sources.items()}
        out["unknown_source"] = self.unknown_source_events
        return out

    def mix(self, k: int, commands: Mapping[str, np.ndarray | Sequence[float] | None],
            meant: Mapping[str, int] | None = None) -> np.ndarray:
        """Mix the step-k commands (source -> array of m increments [rad], or None = none).

        Parameters
        ----------
        k : int
            The step mixed.
        commands : mapping source -> array (m,) [rad] or None
            Increments on trim. A source not configured is counted (``unknown_source``) and
            ignored; one without m finite values is counted (``nonfinite_events``) and
            its source starts fading, as a missing one does once stale.
        meant : mapping source -> int, optional
            The step each command was meant for (default k; an earlier one for a late
            command, :attr:`rsra_sim.link.CommandPath.meant`). Under ``advance_nrev`` a late
            command's N/rev part is moved on by the steps it is late, as a missed one's is.

        Returns
        -------
        ndarray (m,)
            The applied input [rad] after lag, servo, rate and position limits: the
            actuation's :attr:`u` buffer, overwritten by the next call.

        Notes
        -----
        Small fixed-size vectors: plain Python floats are faster here than numpy calls.
        """
        for name in commands:
            if name not in self.sources:
                self.unknown_source_events += 1
        m = self.m
        total = list(self._trim_l)
        for name, src in self.sources.items():
            v = self._source_value(k, name, src, commands.get(name), meant)
            for i in range(m):
                total[i] += v[i]
        y = self._y_l
        a = self.lag_alpha
        for i in range(m):
            y[i] = y[i] + a * (total[i] - y[i]) if a != 1.0 else total[i]
        if self.servo is not None:
            y = self.servo.step(y)
        self._limit(y)
        return self.u

    def _source_value(self, k: int, name: str, src: _Source,
                      cmd: np.ndarray | Sequence[float] | None,
                      meant: Mapping[str, int] | None) -> list[float]:
        """Source ``name``'s contribution at step k [rad]: its command if it came and is
        finite, else its last one held, advanced in N/rev phase or fading once stale."""
        pred = self.predictor
        advanced = None
        if cmd is not None:
            advanced = self._take(k, name, src, cmd, meant)
        elif src.last_k >= 0 and not src.decaying and k - src.last_k > self.stale_after[name]:
            src.stale_events += 1
            src.decaying = True
            src.fade = 1.0
        elif (pred is not None and src.last_k >= 0 and not src.decaying
              and name in self.predict_sources):
            advanced = pred.advance(name, k)   # None: not warmed up yet
            if advanced is not None:
                pred.predicted += 1
        if src.decaying and pred is not None and name in self.predict_sources:
            # the fade of the command as advance_nrev holds it (its N/rev part moving
            # on in phase), not of a frozen instant of the oscillation
            advanced = pred.advance(name, k)
        v = src.value_l if advanced is None else advanced.tolist()
        if src.decaying:
            d = self.decay
            if advanced is None:
                v = src.value_l = [x * d for x in v]
            else:
                src.fade *= d
                v = [x * src.fade for x in v]
        return v

    def _take(self, k: int, name: str, src: _Source, cmd: np.ndarray | Sequence[float],
              meant: Mapping[str, int] | None) -> np.ndarray | None:
        """A command that came: kept if it has m finite values (else counted, and the source
        starts fading); under ``advance_nrev`` a late one moved on to step k (returned)."""
        c = cmd.tolist() if isinstance(cmd, np.ndarray) else list(cmd)
        ok = len(c) == self.m
        if ok:
            try:
                ok = math.isfinite(math.fsum(c))   # inf/NaN anywhere -> not finite
            except (TypeError, OverflowError):
                ok = False
        if not ok:
            src.nonfinite_events += 1
            if not src.decaying:
                src.fade = 1.0
            src.decaying = True
            return None
        src.value_l = [float(v) for v in c]
        src.last_k = k
        src.decaying = False
        src.received += 1
        pred = self.predictor
        if pred is not None and name in self.predict_sources:
            j = k if meant is None else min(k, meant.get(name, k))
            pred.delivered(name, src.value_l, j)
            if j < k:   # late: its N/rev phase moved on to step k
                return pred.advance(name, k)
        return None

    def _limit(self, y: list[float]) -> None:
        """The rate limit, then the position limits, from the lagged (servo) demand ``y``;
        sets :attr:`u`, :attr:`rate_limited` and :attr:`saturated`."""
        u = self._u_l
        rl = self._rl_l
        sat = self._sat_l
        for i in range(self.m):
            du = y[i] - u[i]
            lim = self._max_du_l[i]
            if du > lim:
                du, rl[i] = lim, True
            elif du < -lim:
                du, rl[i] = -lim, True
            else:
                rl[i] = False
            ui = u[i] + du
            if ui > self._hi_l[i]:
                ui, sat[i] = self._hi_l[i], True
            elif ui < self._lo_l[i]:
                ui, sat[i] = self._lo_l[i], True
            else:
                sat[i] = False
            u[i] = ui
        self.u[:] = u
        self.rate_limited[:] = rl
        self.saturated[:] = sat
