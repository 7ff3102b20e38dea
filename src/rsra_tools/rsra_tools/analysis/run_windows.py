"""Real time judged over the whole run: consecutive windows after the fixed ones (pure numpy).

The fixed windows (:mod:`.windows`) judge a second or two after switch-on; a real-time run of
minutes can degrade later (CPU contention, slipped ticks) with no word in them. A run longer
than its fixed windows gets consecutive windows from the start of the "after" window to the
end of the data, each ``window_s`` (default 5 s) floored to whole revolutions (so the N/rev
fits stay unbiased, as in the fixed windows). In each:

- the truth attenuation of every axis against the fixed "before" level (the same
  :func:`.levels.channel_axes` as the fixed windows: a floor-limited figure is a bound);
- what happened to the loop's timing, from the cumulative counters of the status messages
  (SimulatorStatus every ``status_period_steps``, ControllerStatus every step): late
  commands (command age 1 and 2+), deadline misses, the simulator's stale events, the
  controller's stale events and the p99 of its compute time.

The median and worst of each axis over the windows are reported; a window whose attenuation
on a headline axis (w_dot, p_dot, q_dot) falls more than ``fall_db`` (6 dB) below the first
window's (or the run's median, where that is higher: a first window spoiled by a real-time
graph's start-up would otherwise hide every fall) is flagged with its cause. A floor-limited
figure counts too: its bound falls when the residual near N/rev rises (slips leave
broadband, not only N/rev, vibration), which is a fall of the judged level.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from rsra_common.interfaces import CONTROLLER_STATUS, SIM_STATUS

from .channels import AXES
from .levels import channel_axes
from .off_harmonic import flagged_axes, window_off_harmonic

__all__ = ["run_windows", "format_run_windows", "DEFAULT_WINDOW_S", "FALL_DB", "HEADLINE_AXES"]

DEFAULT_WINDOW_S = 5.0
FALL_DB = 6.0
HEADLINE_AXES = ("w_dot", "p_dot", "q_dot")
#: SimulatorStatus counters (cumulative) reported per window; absent in older bags
_SIM_COUNTERS = ("command_age_0", "command_age_1", "command_age_2plus", "deadline_misses",
                 "stale_commands", "lockstep_timeouts")


def _cumulative(td, field: str, t: float) -> float:
    """The counter's value at time t: the last message stamped at or before t (0 before)."""
    i = int(np.searchsorted(td.t, t, side="right")) - 1
    return 0.0 if i < 0 else float(td[field][i])


def _window_bounds(win, t_end: float, window_s: float) -> list:
    rev = win.revolution_s
    n_rev = int(math.floor(window_s / rev + 1e-9))
    if n_rev < 1:
        raise ValueError(f"run window {window_s:g} s is shorter than one revolution "
                         f"({rev:.4f} s)")
    length = n_rev * rev
    out = []
    t0 = win.after[0]
    while t0 + length <= t_end + 1e-9:
        out.append((t0, t0 + length))
        t0 += length
    return out


def _timing(run, t0: float, t1: float) -> dict:
    """The loop's timing facts of ``[t0, t1)`` (None where the bag lacks the counter)."""
    out: dict = {}
    st = run.topics.get(SIM_STATUS)
    # counts per window need status messages inside it (the node: every status_period_steps;
    # an in-process bag has one, at the end): otherwise they are unknown, not zero
    if st is not None and not np.any((st.t >= t0) & (st.t < t1)):
        st = None
    for f in _SIM_COUNTERS:
        if st is not None and f in st.fields and len(st.t):
            out[f] = int(round(_cumulative(st, f, t1) - _cumulative(st, f, t0)))
        else:
            out[f] = None
    a1, a2 = out["command_age_1"], out["command_age_2plus"]
    out["late_commands"] = None if a1 is None else a1 + (a2 or 0)
    cs = run.topics.get(CONTROLLER_STATUS)
    out["controller_stale_events"] = None
    out["compute_time_us_p99"] = None
    if cs is not None and len(cs.t):
        if "stale_events" in cs.fields:
            out["controller_stale_events"] = int(round(_cumulative(cs, "stale_events", t1)
                                                       - _cumulative(cs, "stale_events", t0)))
        if "compute_time_us" in cs.fields:
            m = (cs.t >= t0) & (cs.t < t1)
            if m.any():
                out["compute_time_us_p99"] = float(np.percentile(cs["compute_time_us"][m], 99))
    return out


def _slips(tm: dict) -> list:
    parts = []
    if tm.get("late_commands"):
        parts.append(f"{tm['late_commands']} late commands ({tm['command_age_1']} one step, "
                     f"{tm['command_age_2plus']} two or more)")
    if tm.get("deadline_misses"):
        parts.append(f"{tm['deadline_misses']} deadline misses")
    if tm.get("stale_commands"):
        parts.append(f"{tm['stale_commands']} stale command events")
    if tm.get("controller_stale_events"):
        parts.append(f"{tm['controller_stale_events']} controller stale events")
    if tm.get("lockstep_timeouts"):
        parts.append(f"{tm['lockstep_timeouts']} lockstep timeouts")
    return parts


def _cause(tm: dict, prev: dict | None, first: dict) -> str:
    """Why a window fell, from its timing facts (and the previous window's)."""
    parts = _slips(tm)
    c, c0 = tm.get("compute_time_us_p99"), first.get("compute_time_us_p99")
    cpu = ""
    if c is not None and c0 is not None and c0 > 0 and c > 1.5 * c0:
        cpu = (f"; controller compute p99 {c:.0f} us against {c0:.0f} us in the first window "
               f"(CPU contention)")
    if parts:
        return "the loop slipped: " + ", ".join(parts) + cpu
    if prev is not None and _slips(prev):
        return ("no slip in the window, after the previous window's " + ", ".join(_slips(prev))
                + cpu)
    if tm.get("late_commands") is None:
        return ("timing unknown: no simulator status in the window with the command-age "
                "counters (an in-process bag, or one recorded before them)" + cpu)
    return "no late command, deadline miss or stale event: not the loop's timing" + cpu


def _headline(entry: dict):
    """What a window can claim [dB]: the one-sided 95 % bound where the after level is not
    resolved, else the point estimate (the fixed windows' headline rule)."""
    ci = entry.get("attenuation_ci95_db")
    if entry.get("bound") == "lower_95" and ci is not None:
        return ci[0]
    return entry.get("attenuation_db")


def run_windows(run, judged, win, w: float, phase0: float, *,
                window_s: float = DEFAULT_WINDOW_S, fall_db: float = FALL_DB) -> dict | None:
    """Consecutive windows over the whole run (see module docstring), or None.

    Parameters
    ----------
    run : RunData
        The bag (status topics for the timing facts).
    judged : Series
        The judged channel (:mod:`.channels`).
    win : Windows
        The fixed windows (the "before" level is the reference).
    w : float
        N/rev frequency [rad/s].
    phase0 : float
        Its phase reference [rad], as for the fixed windows.
    window_s : float
        Nominal window length [s], floored to whole revolutions.
    fall_db : float
        A headline axis this far [dB] below the reference is flagged.

    Returns
    -------
    dict or None
        None when the fixed windows lack a before or after window, the data after the
        after window is shorter than that window, or fewer than two consecutive windows
        fit. Else ``window_s`` (floored), ``fall_db``, ``windows`` [{``t0``, ``t1``,
        ``attenuation_db`` {axis}, ``floor_limited`` {axis}, ``headline_db`` {axis},
        the timing facts (command ages, deadline misses, stale events, ``late_commands``,
        ``controller_stale_events``, ``compute_time_us_p99``), ``flagged``,
        ``fell_axes``, ``cause``, ``off_harmonic`` {axis: :func:`.off_harmonic.judge_line`},
        ``ringing_axes``}], ``reference_db`` {axis}, ``median_db`` {axis},
        ``worst_db`` {axis}, ``worst_window`` {axis: index}, ``flagged`` [indices of a
        fall], ``ringing`` [indices of a flagged off-harmonic line].

    Raises
    ------
    ValueError
        If ``window_s`` is shorter than one revolution.
    """
    if win.before is None or win.after is None:
        return None
    t_end = judged.t_end
    if t_end - win.after[1] < win.after[1] - win.after[0]:
        return None            # nothing beyond the fixed windows
    bounds = _window_bounds(win, t_end, window_s)
    if len(bounds) < 2:
        return None
    rows = []
    for t0, t1 in bounds:
        axes = channel_axes(judged, dataclasses.replace(win, after=(t0, t1)), w, phase0, AXES)
        row = {"t0": t0, "t1": t1,
               "attenuation_db": {ax: axes[ax]["attenuation_db"] for ax in AXES},
               "floor_limited": {ax: axes[ax]["floor_limited"] for ax in AXES},
               "headline_db": {ax: _headline(axes[ax]) for ax in AXES},
               "off_harmonic": window_off_harmonic(
                   judged, t0, t1, w / (2 * math.pi), AXES,
                   {ax: axes[ax]["n_rev_after"] for ax in AXES}, run)}
        row["ringing_axes"] = flagged_axes(row["off_harmonic"])
        row.update(_timing(run, t0, t1))
        rows.append(row)
    first = rows[0]
    med: dict = {}
    worst: dict = {}
    worst_i: dict = {}
    for ax in AXES:
        v = [(r["headline_db"][ax], i) for i, r in enumerate(rows)
             if r["headline_db"][ax] is not None]
        med[ax] = float(np.median([x for x, _ in v])) if v else None
        worst[ax], worst_i[ax] = min(v) if v else (None, None)
    # the reference: the first window, or the run's median where that is higher (a first
    # window spoiled by the start-up of a real-time graph would otherwise hide every fall)
    ref = {ax: max((x for x in (first["headline_db"][ax], med[ax]) if x is not None),
                   default=None) for ax in HEADLINE_AXES}
    flagged = []
    for i, row in enumerate(rows):
        fell = []
        for ax in HEADLINE_AXES:
            # on what each window can claim: its point estimate, or its one-sided 95 % bound
            # where the after level is at the noise floor (never a point estimate of noise)
            a, a0 = row["headline_db"][ax], ref[ax]
            if a is not None and a0 is not None and a < a0 - fall_db:
                fell.append(ax)
        row["fell_axes"] = fell
        row["flagged"] = bool(fell)
        row["cause"] = _cause(row, rows[i - 1] if i else None, first) if fell else None
        if fell:
            flagged.append(i)
    return {"window_s": bounds[0][1] - bounds[0][0], "fall_db": fall_db, "windows": rows,
            "reference_db": ref,
            "ringing": [i for i, r in enumerate(rows) if r["ringing_axes"]],
            "median_db": med, "worst_db": worst, "worst_window": worst_i, "flagged": flagged}


def _fmt_db(v, floor) -> str:
    if v is None:
        return "   --"
    return f"{'>=' if floor else '  '}{v:5.1f}"


def format_run_windows(rw: dict | None) -> list[str]:
    """Report lines of :func:`run_windows`: rows, median, worst, reference, flagged windows.

    Parameters
    ----------
    rw : dict or None
        A result of :func:`run_windows`.

    Returns
    -------
    list of str
        Empty for None or an empty result.
    """
    if not rw:
        return []
    ax = HEADLINE_AXES
    n = len(rw["windows"])
    lines = [f"Whole run: {n} consecutive windows of {rw['window_s']:.3f} s (truth attenuation "
             f"[dB] against the before level; '>=' the one-sided 95 % bound, the after level at "
             f"the noise floor; late = command age 1/2+)",
             "  window [s]        " + "  ".join(f"{a:>7}" for a in ax)
             + "   late 1/2+  misses  stale  ctrl-stale  compute p99 [us]"]

    def n_(v):
        return "-" if v is None else str(v)
    for r in rw["windows"]:
        att = "  ".join(_fmt_db(r["headline_db"][a], r["floor_limited"][a]) for a in ax)
        c = r["compute_time_us_p99"]
        lines.append(f"  {r['t0']:7.2f}-{r['t1']:7.2f}  {att}   {n_(r['command_age_1']):>4}/"
                     f"{n_(r['command_age_2plus']):<4}  {n_(r['deadline_misses']):>6}  "
                     f"{n_(r['stale_commands']):>5}  {n_(r['controller_stale_events']):>10}  "
                     f"{'-' if c is None else f'{c:.0f}':>8}"
                     + ("  << FELL" if r["flagged"] else "")
                     + ("  << RINGING" if r.get("ringing_axes") else ""))
    lines.append("  median            " + "  ".join(
        "   --" if rw["median_db"][a] is None else f"  {rw['median_db'][a]:5.1f}" for a in ax))
    lines.append("  worst             " + "  ".join(
        "   --" if rw["worst_db"][a] is None else f"  {rw['worst_db'][a]:5.1f}" for a in ax))
    ref = rw.get("reference_db") or {}
    lines.append("  reference         " + "  ".join(
        "   --" if ref.get(a) is None else f"  {ref[a]:5.1f}" for a in ax)
        + "   (the first window, or the run's median where higher)")
    if rw["flagged"]:
        for i in rw["flagged"]:
            r = rw["windows"][i]
            lines.append(f"  FLAGGED {r['t0']:.2f}-{r['t1']:.2f} s: {', '.join(r['fell_axes'])} "
                         f"more than {rw['fall_db']:g} dB below the reference; cause: "
                         f"{r['cause']}")
    else:
        lines.append(f"  no window fell more than {rw['fall_db']:g} dB below the reference")
    for r in rw["windows"]:
        for ax in r.get("ringing_axes") or ():
            lines.append(f"  FLAGGED {r['t0']:.2f}-{r['t1']:.2f} s: {ax}: "
                         f"{r['off_harmonic'][ax]['cause']}")
    return lines
