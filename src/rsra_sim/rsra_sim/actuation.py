"""Swashplate command mixing: trim + per-source increments, staleness policy, actuator lag,
rate and authority limits. All angles rad, rates rad/s.

Per source (``sas``, ``vibration_controller``, ...): a finite command received at step k is
its new value. A source whose last valid command is older than ``stale_after_steps`` steps, or
whose latest command is non-finite, is not applied: its last valid value decays to zero as
``exp(-t / stale_decay_time_s)``; each such event is counted. A source that never delivered
contributes zero and is not counted as stale.

Order per step: sum -> optional first-order lag -> rate limit -> authority (trim +/- authority).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import math

import numpy as np

__all__ = ["ActuationSpec", "Actuation"]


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
    """

    trim_rad: tuple = (0.0, 0.0, 0.0, 0.0)
    authority_rad: tuple = (0.1, 0.1, 0.1, 0.1)
    rate_limit_rad_s: tuple = (2.0, 2.0, 2.0, 2.0)
    lag_enabled: bool = False
    lag_time_constant_s: float = 0.02
    sources: tuple = ("sas", "vibration_controller")
    stale_after_steps: int = 5
    stale_decay_time_s: float = 0.05


class _Source:
    __slots__ = ("value_l", "last_k", "decaying", "stale_events", "nonfinite_events", "received")

    def __init__(self, m: int):
        self.value_l = [0.0] * m
        self.last_k = -1
        self.decaying = False
        self.stale_events = 0
        self.nonfinite_events = 0
        self.received = 0


class Actuation:
    """Stateful mixer at step ``dt`` [s]. :meth:`mix` returns the applied u (preallocated).

    Attributes
    ----------
    saturated, rate_limited : ndarray of bool, shape (m,)
        Flags of the last :meth:`mix`.
    unknown_source_events : int
    """

    def __init__(self, spec: ActuationSpec, dt: float):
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
        self.u = np.zeros(m)
        self._y = np.zeros(m)
        self._sum = np.zeros(m)
        self._du = np.zeros(m)
        self.saturated = np.zeros(m, dtype=bool)
        self.rate_limited = np.zeros(m, dtype=bool)
        self.unknown_source_events = 0
        self.reset()

    def reset(self) -> None:
        for s in self.sources.values():
            s.__init__(self.m)
        self.u[:] = self.trim
        self._y[:] = self.trim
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
        out = {name: {"stale_events": s.stale_events, "nonfinite_events": s.nonfinite_events,
                      "received": s.received, "decaying": s.decaying}
               for name, s in self.sources.items()}
        out["unknown_source"] = self.unknown_source_events
        return out

    def mix(self, k: int, commands: Mapping[str, object]) -> np.ndarray:
        """Mix the step-k commands (source -> array of m increments [rad], or None = none).

        Small fixed-size vectors: plain Python floats are faster here than numpy calls.
        """
        for name in commands:
            if name not in self.sources:
                self.unknown_source_events += 1
        m = self.m
        total = list(self._trim_l)
        stale_after = self.spec.stale_after_steps
        for name, src in self.sources.items():
            cmd = commands.get(name)
            if cmd is not None:
                c = cmd.tolist() if isinstance(cmd, np.ndarray) else list(cmd)
                ok = len(c) == m
                if ok:
                    try:
                        ok = math.isfinite(math.fsum(c))   # inf/NaN anywhere -> not finite
                    except (TypeError, OverflowError):
                        ok = False
                if ok:
                    src.value_l = [float(v) for v in c]
                    src.last_k = k
                    src.decaying = False
                    src.received += 1
                else:
                    src.nonfinite_events += 1
                    src.decaying = True
            elif src.last_k >= 0 and not src.decaying and k - src.last_k > stale_after:
                src.stale_events += 1
                src.decaying = True
            v = src.value_l
            if src.decaying:
                d = self.decay
                v = src.value_l = [x * d for x in v]
            for i in range(m):
                total[i] += v[i]
        y = self._y_l
        a = self.lag_alpha
        u = self._u_l
        rl = self._rl_l
        sat = self._sat_l
        for i in range(m):
            y[i] = y[i] + a * (total[i] - y[i]) if a != 1.0 else total[i]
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
        return self.u
