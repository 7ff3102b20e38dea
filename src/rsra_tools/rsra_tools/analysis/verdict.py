"""Whether a run can be trusted: every step recorded (or counted as lost), real time judged.

Both come from the simulator's final SimulatorStatus (``final`` true), which carries, since
the run's start, the distinct steps it published on each of its topics and received on
each command topic, its wall time, and in real time the largest lag of a tick behind its
schedule, the catch-up waits and the schedule's rebases.

``completeness`` ({topic: {published, recorded, missing, counted_by}}): each count against
the messages the bag holds. For the simulator's own topics ``published`` is what it
published; for the command topics it is what the simulator received (a lower bound of what
their sources published: the recorder, subscribed to the same writers, must hold at least
as many). ``missing`` = published - recorded when positive. Without a final status (the run
was cut short, or the status itself lost) the counts of the last recorded status are used:
a lower bound of the loss, said in the warnings.

``realtime`` ({rtf, late_tick_fraction, catch_up_wait_s, max_lag_s, rebases, stale_commands,
missed_command, advanced_commands, verdict, reasons}), real-time runs only (``missed_command``:
the rig's stale-command policy, ``advanced_commands``: how many missed commands
``advance_nrev`` extrapolated, which the run's figures credit):

- "not real time": the schedule fell behind by more than :data:`LAG_LIMIT_S`, or the
  catch-up waits exceed :data:`CATCH_UP_LIMIT` of the run's wall time, or a command source
  fell silent past its stale limit (the flight computer missed its deadlines);
- "degraded": none of those, but judged whole-run windows were flagged;
- "real time": neither.
"""
from __future__ import annotations

from rsra_common.interfaces import SIM_STATUS

__all__ = ["LAG_LIMIT_S", "CATCH_UP_LIMIT", "completeness", "realtime", "add_verdict",
           "is_short", "header_lines", "completeness_lines"]

#: A schedule that fell further behind than this did not keep real time [s].
LAG_LIMIT_S = 0.05
#: Catch-up waits above this fraction of the run's wall time: not real time.
CATCH_UP_LIMIT = 0.01


def _final_status(run):
    """The last recorded SimulatorStatus message, or None."""
    st = run.topics.get(SIM_STATUS)
    return None if st is None else st.last


def completeness(run, warnings: list) -> dict | None:
    """Each topic's messages in the bag against the simulator's published or received count.

    Parameters
    ----------
    run : RunData
    warnings : list of str
        Appended with every loss, and with why the counts are lower bounds or absent.

    Returns
    -------
    dict or None
        ``{topic: {published, recorded, missing, counted_by}}`` (a command source with 0
        received is left out); None without a simulator status, for an in-process run,
        or when the status carries no published counts.
    """
    last = _final_status(run)
    if last is None or str(getattr(last, "clock_mode", "")).startswith("inproc"):
        return None
    topics = list(getattr(last, "published_topics", None) or [])
    if not topics:
        warnings.append("the simulator status carries no published counts (recorded before "
                        "they existed): completeness not checked")
        return None
    if not getattr(last, "final", False):
        warnings.append(f"the simulator's final status is not in the bag (last recorded at "
                        f"step {getattr(last, 'step', '?')}): published counts are those of "
                        "that status, so the missing counts are lower bounds")
    counts = [(t, int(n), "simulator published") for t, n in
              zip(topics, getattr(last, "published_counts", []))]
    counts += [(t, int(n), "simulator received") for t, n in
               zip(getattr(last, "command_topics", None) or [],
                   getattr(last, "command_counts", []))]
    out = {}
    for topic, published, by in counts:
        if topic in ("/rsra/swashplate/sas", "/rsra/swashplate/vibration") and published == 0:
            continue                        # a source that is not in this run
        recorded = int(run.messages.get(topic, 0))
        missing = max(0, published - recorded)
        out[topic] = {"published": published, "recorded": recorded, "missing": missing,
                      "counted_by": by}
        if missing:
            warnings.append(f"{topic}: {missing} of {published} messages "
                            f"({by.split()[1]} by the simulator) are not in the bag "
                            f"({100.0 * missing / max(published, 1):.2f} % lost)")
    return out


def is_short(result: dict) -> bool:
    """Whether the analysis found a topic short of what was published.

    Parameters
    ----------
    result : dict
        An analysis result (its ``completeness``).

    Returns
    -------
    bool
    """
    comp = result.get("completeness") or {}
    return any(e.get("missing") for e in comp.values())


def realtime(run, run_windows: dict | None) -> dict | None:
    """The real-time judgement of a ``clock_mode: realtime`` run (see module docstring).

    Parameters
    ----------
    run : RunData
    run_windows : dict or None
        :func:`.run_windows.run_windows` result; its flagged windows make a run
        "degraded".

    Returns
    -------
    dict or None
        ``rtf``, ``late_tick_fraction``, ``catch_up_wait_s`` [s], ``max_lag_s`` [s],
        ``rebases``, ``stale_commands``, the two limits, ``missed_command``,
        ``advanced_commands``, ``verdict`` ("real time", "degraded", "not real time" or
        "unknown" for a status without lag figures) and ``reasons``; None unless the
        last simulator status is of a real-time run.
    """
    last = _final_status(run)
    if last is None or getattr(last, "clock_mode", "") != "realtime":
        return None
    steps = int(getattr(last, "step", 0))
    rate = float(getattr(last, "step_rate_hz", 0.0)) or 1.0
    wall = float(getattr(last, "wall_s", 0.0) or 0.0)
    wait = float(getattr(last, "catch_up_wait_s", 0.0) or 0.0)
    lag = float(getattr(last, "max_lag_s", 0.0) or 0.0)
    rebases = int(getattr(last, "rebases", 0) or 0)
    stale = int(getattr(last, "stale_commands", 0) or 0)
    r: dict = {"rtf": (steps / rate / wall) if wall > 0 else None,
               "late_tick_fraction": int(getattr(last, "deadline_misses", 0)) / max(steps, 1),
               "catch_up_wait_s": wait, "max_lag_s": lag, "rebases": rebases,
               "stale_commands": stale, "lag_limit_s": LAG_LIMIT_S,
               "catch_up_limit_fraction": CATCH_UP_LIMIT,
               # the rig's own stale-command handling, credited in every figure of the run
               "missed_command": getattr(last, "missed_command", None) or None,
               "advanced_commands": int(getattr(last, "advanced_commands", 0) or 0)}
    reasons = []
    if not hasattr(last, "max_lag_s"):
        reasons.append("the status carries no lag figures (recorded before they existed)")
    if lag > LAG_LIMIT_S:
        reasons.append(f"the schedule fell {lag:.3f} s behind (limit {LAG_LIMIT_S:g} s; "
                       f"{rebases} rebase{'s' * (rebases != 1)})")
    if wall > 0 and wait > CATCH_UP_LIMIT * wall:
        reasons.append(f"late ticks waited {wait:.2f} s for their commands, "
                       f"{100 * wait / wall:.2f} % of the run (limit {100 * CATCH_UP_LIMIT:g} %)")
    if stale:
        reasons.append(f"a command source fell silent past its stale limit {stale} "
                       f"time{'s' * (stale != 1)}")
    verdict = "not real time" if reasons else "real time"
    flagged = (run_windows or {}).get("flagged") or []
    if flagged:
        reasons.append(f"{len(flagged)} whole-run window{'s' * (len(flagged) != 1)} flagged")
        verdict = "degraded" if verdict == "real time" else verdict
    if not hasattr(last, "max_lag_s"):
        verdict = "unknown"
    r["verdict"], r["reasons"] = verdict, reasons
    return r


def add_verdict(run, result: dict) -> None:
    """Put ``completeness`` and ``realtime`` into ``result``; warn on a verdict but "real time".

    Parameters
    ----------
    run : RunData
    result : dict
        Modified in place (``completeness``, ``realtime``, ``warnings``).
    """
    warnings = result.setdefault("warnings", [])
    result["completeness"] = completeness(run, warnings)
    rt = realtime(run, result.get("run_windows"))
    result["realtime"] = rt
    if rt is not None and rt["verdict"] != "real time":
        warnings.append(f"real time: {rt['verdict']}: " + "; ".join(rt["reasons"]))


def header_lines(result: dict) -> list[str]:
    """The report header's verdict lines (Markdown).

    Parameters
    ----------
    result : dict
        An analysis result with :func:`add_verdict` applied.

    Returns
    -------
    list of str
        The real-time line and the data-lost line where they apply, each followed by
        an empty line; [] for neither.
    """
    out = []
    rt = result.get("realtime")
    if rt is not None:
        why = f" ({'; '.join(rt['reasons'])})" if rt["reasons"] else ""
        rtf = rt.get("rtf")
        out += [f"**Real time: {rt['verdict']}**{why}. Real-time factor "
                f"{'–' if rtf is None else f'{rtf:.3f}'}, late ticks "
                f"{100 * rt['late_tick_fraction']:.2f} %, catch-up waits "
                f"{rt['catch_up_wait_s']:.3f} s, max lag {1e3 * rt['max_lag_s']:.1f} ms, "
                f"{rt['rebases']} rebases." + _policy_text(rt), ""]
    if is_short(result):
        out += ["**Data lost:** " + "; ".join(completeness_lines(result)) + ".", ""]
    return out


def _policy_text(rt: dict) -> str:
    """The rig's stale-command policy, when the run's figures rely on it."""
    if rt.get("missed_command") == "advance_nrev":
        return (f" Missed commands: advance_nrev (the rig extrapolated "
                f"{rt['advanced_commands']} missed commands along N/rev; the figures credit it).")
    if rt.get("missed_command"):
        return f" Missed commands: {rt['missed_command']}."
    return ""


def completeness_lines(result: dict) -> list[str]:
    """One line per topic short of what was published.

    Parameters
    ----------
    result : dict
        An analysis result.

    Returns
    -------
    list of str
        ``"<topic> <missing> of <published> missing"``.
    """
    comp = result.get("completeness") or {}
    return [f"{t} {e['missing']} of {e['published']} missing" for t, e in comp.items()
            if e["missing"]]
