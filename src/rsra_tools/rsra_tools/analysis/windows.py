"""Fixed analysis windows, independent of run length (pure python).

Before: the last ``before_s`` before switch-on, floored to whole rotor
revolutions (``2 pi / Omega``) and clipped to the data start (then floored
again). After: starts at switch-on + settle and lasts ``after_s`` floored to
whole revolutions. A whole number of revolutions is a whole number of N/rev
and 2N/rev cycles, so the harmonic fits are unbiased by partial cycles and the
fitted bins fall on periodogram bins.

An open-loop run (no switch-on) gets one *level* window: the last
``before_s`` of the run, floored to whole revolutions, reported as "before".
Windows are half-open ``[t0, t1)`` in sample time [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rsra_common.interfaces import CONTROLLER_STATUS as CTRL_STATUS


@dataclass
class Windows:
    """Analysis windows [s] and how they were made.

    Attributes
    ----------
    before, after : (t0, t1) or None
        ``after`` is None for an open-loop run or a run too short for it.
    t_on : float or None
        Switch-on [s].
    settle_s : float or None
        Switch-on to the start of ``after`` [s].
    settle_rule : str
        ``'<x> s'`` or ``'<k> tau'``.
    revolution_s : float
        ``2 pi / Omega`` [s].
    n_rev_before, n_rev_after : int
        Whole revolutions in each window (0 when absent).
    level_window : bool
        Open loop: ``before`` is the run's level window.
    before_s, after_s : float
        Nominal window lengths asked for [s] (before flooring).
    """
    before: tuple[float, float] | None
    after: tuple[float, float] | None
    t_on: float | None
    settle_s: float | None
    settle_rule: str
    revolution_s: float
    n_rev_before: int = 0
    n_rev_after: int = 0
    level_window: bool = False
    before_s: float = 1.0
    after_s: float = 1.0

    def as_dict(self) -> dict:
        """The windows as the JSON ``windows`` entry.

        Returns
        -------
        dict
            ``before``, ``after`` ([t0, t1] or None), ``switch_on_s``, ``settle_s``,
            ``settle_rule``, ``revolution_s``, ``revolutions`` {before, after},
            ``level_window``, ``before_s``, ``after_s``.
        """
        return {'before': None if self.before is None else list(self.before),
                'after': None if self.after is None else list(self.after),
                'switch_on_s': self.t_on, 'settle_s': self.settle_s,
                'settle_rule': self.settle_rule, 'revolution_s': self.revolution_s,
                'revolutions': {'before': self.n_rev_before, 'after': self.n_rev_after},
                'level_window': self.level_window, 'before_s': self.before_s,
                'after_s': self.after_s}


def switch_on_time(run) -> float | None:
    """Header stamp of the first ControllerStatus with ``enabled`` true.

    Parameters
    ----------
    run : RunData

    Returns
    -------
    float or None
        [s]; None without a controller status topic (or its ``enabled`` field), or if it
        never is.
    """
    st = run.topics.get(CTRL_STATUS)
    if st is None or 'enabled' not in st.fields:
        return None
    idx = np.flatnonzero(st['enabled'])
    return float(st.t[idx[0]]) if len(idx) else None


def _whole(length_s: float, rev: float) -> int:
    return int(math.floor(length_s / rev + 1e-9))


def fixed_windows(t_first: float, t_end: float, t_on: float | None, omega: float, *,
                  before_s: float = 1.0, settle_s: float = 1.0, after_s: float = 1.0,
                  settle_rule: str | None = None, warnings: list | None = None) -> Windows:
    """The before/after (or open-loop level) windows.

    Parameters
    ----------
    t_first : float
        First sample time usable for the before window [s] (data start).
    t_end : float
        End of the data [s] (last sample time + one sample period).
    t_on : float or None
        Switch-on [s]; None = open loop.
    omega : float
        Rotor speed [rad/s].
    before_s, settle_s, after_s : float
        Nominal before length, settle time and after length [s].
    settle_rule : str, optional
        How ``settle_s`` was chosen (report text); default ``'<settle_s> s'``.
    warnings : list, optional
        Appended with what is missing when a window does not fit.

    Returns
    -------
    Windows
        ``before`` is None with less than one revolution of data before switch-on (or
        the end, open loop); ``after`` is None for an open-loop run or when the data end
        before it does.

    Raises
    ------
    ValueError
        If ``omega`` is not > 0, ``before_s`` or ``after_s`` is shorter than one
        revolution, or ``settle_s`` is negative.
    """
    warnings = [] if warnings is None else warnings
    if not omega > 0:
        raise ValueError(f'rotor speed {omega} rad/s: no revolution to floor windows to')
    rev = 2 * math.pi / omega
    for name, v in (('before_s', before_s), ('after_s', after_s)):
        if not v >= rev:
            raise ValueError(f'{name} = {v} s is shorter than one revolution ({rev:.4f} s)')
    if not settle_s >= 0:
        raise ValueError(f'settle_s = {settle_s} s must be >= 0')
    rule = settle_rule or f'{settle_s:g} s'
    nb = _whole(before_s, rev)
    end = t_end if t_on is None else t_on
    what = 'the end of the run' if t_on is None else 'switch-on'
    if end - nb * rev < t_first - 1e-9:
        nb_fit = _whole(end - t_first, rev)
        warnings.append(f'"before" window clipped to the data start: {nb_fit} of {nb} '
                        f'revolutions available before {what} ({end - t_first:.3f} s of data)')
        nb = nb_fit
    before = (end - nb * rev, end) if nb >= 1 else None
    if before is None:
        warnings.append(f'less than one revolution ({rev:.3f} s) of data before {what}: '
                        'no "before" levels')
    if t_on is None:
        return Windows(before, None, None, None, 'open loop', rev, nb if before else 0,
                       0, True, before_s, after_s)
    na = _whole(after_s, rev)
    a0 = t_on + settle_s
    a1 = a0 + na * rev
    after: tuple[float, float] | None = (a0, a1)
    if a1 > t_end + 1e-9:
        warnings.append(
            f'run too short for the "after" window: it needs data up to {a1:.3f} s '
            f'(switch-on {t_on:.3f} s + settle {settle_s:.3f} s ({rule}) + {na} revolutions '
            f'{na * rev:.3f} s) but the data end at {t_end:.3f} s ({a1 - t_end:.3f} s '
            'missing): no "after" levels; record a longer run or shorten --settle/--after')
        after, na = None, 0
    return Windows(before, after, t_on, settle_s, rule, rev, nb if before else 0, na, False,
                   before_s, after_s)
