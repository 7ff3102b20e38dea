"""The smallest plant change that destabilises a loop (pure: no rclpy).

For each :data:`~rsra_tools.stability.perturb.PERTURBATIONS` entry and direction, the loop of
the scenario's controller (as designed) on the changed plant is formed
(:func:`loop_on`: re-trimmed, re-linearised, cached) and judged by :func:`loop_stability`:
the least damping ratio over the oscillatory modes (``|Im s| > 1 rad/s``), or -1 when the
change adds a slow unstable root (``|Im s| <= 1 rad/s``) the nominal loop does not have.
Destabilised: that figure <= 0.

Search (:func:`smallest_destabilising`): trial values on a dyadic ladder towards the search
limit (limit / 2^k, k = 5 .. 0: shared between designs, so the cache serves them), the first
unstable one bracketing, then bisection to the perturbation's tolerance. A value at which the
plant does not trim ends the search there (reported). Delays are integers: scanned step by
step. Result ``Finding``: the value, or None with ``limit`` (``> limit``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from rsra_tools.stability.margins import MODE_MIN_IMAG, oscillatory_zeta
from rsra_tools.stability.perturb import PERTURBATIONS, delay_limit_down, perturbed_scenario

__all__ = ["loop_on", "loop_stability", "Finding", "smallest_destabilising",
           "perturbation_table", "bisect_sign_change", "search_direction"]


def loop_on(sc, initial=None):
    """The discrete closed loop of ``sc``, its plant linearisation cached.

    Parameters
    ----------
    sc : Scenario
        The scenario (controller as designed, plant as set).
    initial : TrimResult, optional
        A nearby plant's trim the blade-element plant is trimmed from.

    Returns
    -------
    ClosedLoop
        :func:`rsra_tools.stability.closed_loop.closed_loop` with
        :func:`rsra_tools.stability.loop_model.plant_loop_model`.

    Raises
    ------
    rsra_sim.blade_element.params.TrimError
        The plant does not trim.
    NotModelled
        A part of the scenario the discrete model leaves out.
    """
    from rsra_tools.stability.closed_loop import closed_loop
    from rsra_tools.stability.loop_model import plant_loop_model
    return closed_loop(sc, loop_model=plant_loop_model(sc, initial=initial))


def _slow_unstable(cl) -> int:
    with np.errstate(divide="ignore", invalid="ignore"):     # the delay lines' zero roots
        s = np.log(np.asarray(cl.eigenvalues, complex)) * cl.rate_hz
    return int(np.sum((s.real > 0) & (np.abs(s.imag) <= MODE_MIN_IMAG)))


def loop_stability(cl, nominal_slow_unstable: int = 0) -> float:
    """The least oscillatory damping ratio of ``cl``; -1 on a new slow unstable root.

    Parameters
    ----------
    cl : ClosedLoop
        The discrete loop.
    nominal_slow_unstable : int
        Slow unstable roots (``Re s > 0``, ``|Im s| <= MODE_MIN_IMAG``) the nominal loop has
        of its own (e.g. a phugoid at speed); more than these gives -1.

    Returns
    -------
    float
        The figure of the search: > 0 stable; ``inf`` with no oscillatory mode.
    """
    if _slow_unstable(cl) > nominal_slow_unstable:
        return -1.0
    return oscillatory_zeta(cl)[0]


@dataclass
class Finding:
    """The smallest destabilising change in one direction.

    ``value``: in the perturbation's unit (None: none found up to ``limit``); ``zeta_at``:
    the loop's figure there (or at the limit); ``note``: e.g. where trim failed;
    ``evaluations``: the loops formed."""

    name: str
    direction: int
    value: float | None
    limit: float
    zeta_at: float
    note: str = ""
    evaluations: int = 0
    trace: list = field(default_factory=list)
    rate_hz: float | None = None

    def text(self) -> str:
        """The finding as printed: the value, ``> limit`` (none found) or ``n/a``, with its note."""
        p = PERTURBATIONS[self.name]
        if self.value is None:
            if self.limit == 0:
                return "n/a"
            return f"> {p.describe(self.limit, self.rate_hz)}" + (
                f" ({self.note})" if self.note else "")
        return p.describe(self.value, self.rate_hz) + (f" ({self.note})" if self.note else "")

    def to_dict(self) -> dict:
        """The finding as a JSON-able dict (``text`` included, no trace)."""
        return {"name": self.name, "direction": self.direction, "value": self.value,
                "limit": self.limit, "zeta_at": _f(self.zeta_at), "text": self.text(),
                "note": self.note, "evaluations": self.evaluations}


def _f(x):
    return float(x) if x is not None and math.isfinite(x) else None


def bisect_sign_change(f: Callable[[float], float], good: float, bad: float, tol: float,
                       f_bad: float) -> tuple[float, float]:
    """Bisect ``f`` between a stable and a destabilising value to ``tol``.

    Parameters
    ----------
    f : callable
        ``f(x)``, > 0 stable.
    good : float
        A value with ``f(good) > 0``.
    bad : float
        A value with ``f(bad) <= 0``.
    tol : float
        Stop when ``|bad - good| <= tol`` (> 0).
    f_bad : float
        ``f(bad)``, returned if ``bad`` is never moved.

    Returns
    -------
    bad : float
        The destabilising end of the final bracket.
    f_bad : float
        ``f`` there.

    Raises
    ------
    Exception
        Whatever ``f`` raises.
    """
    while abs(bad - good) > tol:
        mid = 0.5 * (good + bad)
        fm = f(mid)
        if fm > 0:
            good = mid
        else:
            bad, f_bad = mid, fm
    return bad, f_bad


def _ladder(limit: float, steps: int = 6) -> list:
    return [limit / 2 ** k for k in range(steps - 1, -1, -1)]


def search_direction(f: Callable[[float], float], direction: int, limit: float,
                     tolerance: float, *, integer: bool = False,
                     errors: tuple = ()) -> tuple[float | None, float, float, str]:
    """The smallest ``x`` (signed by ``direction``) up to ``|limit|`` with ``f(x) <= 0``.

    Trials: the integers 1, 2, .. (``integer``) or the ladder ``|limit| / 2^k``, k = 5 .. 0,
    then bisection of the first bracket to ``tolerance``.

    Parameters
    ----------
    f : callable
        The loop's figure at a change ``x`` (> 0 stable, ``f(0) > 0``).
    direction : int
        +1 or -1: the sign of the trial values.
    limit : float
        Search limit (its magnitude is used).
    tolerance : float
        Bisection resolution, in ``x``'s unit.
    integer : bool
        Scan integers step by step, no bisection (delays).
    errors : tuple of type
        Exceptions of ``f`` (e.g. the plant does not trim) that end the search at the last
        good value instead of propagating.

    Returns
    -------
    value : float or None
        The destabilising change; ``None`` if none up to the limit (or an error stopped it).
    reached : float
        The limit searched (the last good value when an error ended it).
    f_at : float
        ``f`` at ``value`` (or the last stable trial; NaN before any).
    note : str
        Why the search ended early; empty otherwise.

    Raises
    ------
    Exception
        An exception of ``f`` not in ``errors``.
    """
    trials = (list(range(1, int(abs(limit)) + 1)) if integer else _ladder(abs(limit)))
    good, fz = 0.0, math.nan
    for t in trials:
        x = direction * t
        try:
            z = f(x)
        except errors as exc:
            first = str(exc).splitlines()[0][:80] if str(exc) else type(exc).__name__
            return None, good, fz, f"no trim beyond {good:+g}: {first[:40]}"
        if z <= 0:
            if integer:
                return float(x), limit, z, ""
            try:
                v, zv = bisect_sign_change(f, good, x, tolerance, z)
            except errors:
                return float(x), limit, z, (f"unstable here, stable at {good:+g}; no trim "
                                            f"in between, so not bisected")
            return v, limit, zv, ""
        good, fz = x, z
    return None, limit, fz, ""


def smallest_destabilising(sc, name: str, direction: int, *, nominal_slow: int = 0,
                           limit: float | None = None) -> Finding:
    """The smallest change of perturbation ``name`` in ``direction`` that makes the loop unstable.

    Unstable: :func:`loop_stability` <= 0, found by :func:`search_direction`; a trim failure or
    a refused value (``TrimError``, ``ConfigError``) ends the search with a note.

    Parameters
    ----------
    sc : Scenario
        The scenario (controller as designed).
    name : str
        A key of ``PERTURBATIONS``.
    direction : int
        +1 (up) or -1 (down).
    nominal_slow : int
        Slow unstable roots of the nominal loop (see :func:`loop_stability`).
    limit : float, optional
        Search limit in the perturbation's unit; default its ``limit_up`` / ``limit_down``
        (a delay down: to none, :func:`delay_limit_down`).

    Returns
    -------
    Finding
        ``value`` ``None`` with ``limit`` when none is found; ``limit`` 0: not applicable.

    Raises
    ------
    KeyError
        A name not in ``PERTURBATIONS``.
    """
    from rsra_common.config import ConfigError
    from rsra_sim.blade_element.params import TrimError
    p = PERTURBATIONS[name]
    if limit is None:
        limit = p.limit_up if direction > 0 else p.limit_down
        if p.kind == "delay" and direction < 0:
            limit = delay_limit_down(sc, name)
    if limit == 0:
        return Finding(name, direction, None, 0.0, math.nan, rate_hz=sc.step_rate_hz)
    init = None
    if sc.simulator_settings.plant == "blade_element" and p.kind != "delay":
        from rsra_tools.stability.loop_model import nominal_trim
        init = nominal_trim(sc)
    trace: list = []

    def f(x: float) -> float:
        z = loop_stability(loop_on(perturbed_scenario(sc, {name: x}), init), nominal_slow)
        trace.append((x, z))
        return z

    v, reached, z, note = search_direction(f, direction, float(limit), p.tolerance,
                                           integer=p.kind == "delay",
                                           errors=(TrimError, ConfigError))
    return Finding(name, direction, v, direction * abs(reached), z, note, len(trace), trace,
                   sc.step_rate_hz)


def perturbation_table(sc, names=None, *, progress=None) -> list[Finding]:
    """The smallest destabilising change in both directions of every perturbation in ``names``.

    A nominal loop that is already unstable (an oscillatory root with zeta <= 0) has no
    smallest destabilising change: every row is then 0 with the note saying so, and no search
    is made (a search would only find its own tolerance).

    Parameters
    ----------
    sc : Scenario
        The scenario (controller as designed).
    names : sequence of str, optional
        Perturbation names; default all that apply to the scenario's plant (on the linear
        plant only Omega and the delays).
    progress : callable, optional
        ``progress(finding)`` called with each :class:`Finding`.

    Returns
    -------
    list of Finding
        Down then up for each name, in order.

    Raises
    ------
    rsra_sim.blade_element.params.TrimError
        The nominal plant does not trim.
    KeyError
        A name not in ``PERTURBATIONS``.
    """
    nominal = loop_on(sc)
    nominal_slow = _slow_unstable(nominal)
    zeta0 = loop_stability(nominal, nominal_slow)
    if names is None:
        names = [n for n, p in PERTURBATIONS.items()
                 if p.kind != "blade_element" or sc.simulator_settings.plant == "blade_element"]
    out = []
    for n in names:
        for d in (-1, +1):
            if zeta0 <= 0:
                fnd = Finding(n, d, 0.0, 0.0, zeta0, "the nominal loop is already unstable",
                              1, rate_hz=sc.step_rate_hz)
            else:
                fnd = smallest_destabilising(sc, n, d, nominal_slow=nominal_slow)
            out.append(fnd)
            if progress:
                progress(fnd)
    return out
