"""The third window of a run whose link was pulled: "after the link returned" (pure numpy).

``rsra run --hil netns --link-fault down@T1:T2`` records when the veth actually went down
and up (run.json ``hil.link_events``, run time [s]). This window starts ``delay_s`` after
the link came back up and lasts ``length_s`` (floored to whole revolutions, as the fixed
windows are); the attenuation is against the run's own "before" window, on the judged
channel (truth), so it reads like the "after" window of :func:`analysis.analyze`.

Beside the levels it reports what the controller did around the outage, from its status
as recorded on the rig: the fade's minimum from link down to 1 s after link up
(``fade_min_down_to_up_plus_1s``: the watchdog sets the fade to 0 on the first step after the
link returns, so this reads 0 whatever happened during the outage; it shows that the
watchdog faded, nothing more), the first status after the link returned with fade back at 1
and not stale (the re-lock), the stale events counted, and the steps missing from the
controller's commands (lost on the link).

What the plant received during the outage (``during_outage``), from the simulator's side (the
rig's recording): of the steps in [link down, link up), how many applied a vibration command
that arrived for that step (``fresh_steps``), how many applied a missed command under the
stale-command policy (``missed_command``: ``hold`` the last one, or ``advance_nrev`` it along
N/rev; ``held_or_advanced_steps``), and how many a decaying stale source (``stale_fade_steps``,
the applied command's ``stale_hold``); and the attenuation in the outage window itself
(whole revolutions from link down, against the run's "before" window).

Run time and simulated time agree in real time. In lockstep the simulated time at a link
event is not known to the orchestrator: the window is then not computed (``None`` with the
reason). (There a short outage is only a pause: the simulator waits for step k's command,
the reliable writers repair the lost samples once the link is back, and the bag is
message-identical to the run without the fault.)
"""
from __future__ import annotations

import math

import numpy as np

from rsra_common.interfaces import CMD_APPLIED, CMD_VIBRATION, CONTROLLER_STATUS

from .channels import rotor_reference
from .core import axis_levels, judged_series
from .windows import Windows

__all__ = ["link_returned", "format_link_returned"]


def _events(hil: dict) -> tuple[float | None, float | None]:
    down = [e["run_time_s"] for e in hil.get("link_events", []) if e["link"] == "down"]
    up = [e["run_time_s"] for e in hil.get("link_events", []) if e["link"] == "up"]
    return (down[0] if down else None), (up[-1] if up else None)


def _controller_story(run, t_down: float, t_up: float) -> dict:
    st = run.topics.get(CONTROLLER_STATUS)
    out: dict = {"fade_min_down_to_up_plus_1s": None, "relocked_at_s": None,
                 "relock_after_link_up_s": None, "stale_events": None,
                 "missing_command_steps": None}
    if st is not None and len(st.t):
        t = np.asarray(st.t, float)
        fade = np.asarray(st["fade"], float)
        stale = np.asarray(st["stale"], bool)
        during = (t >= t_down) & (t < t_up + 1.0)
        if during.any():
            out["fade_min_down_to_up_plus_1s"] = float(fade[during].min())
        # re-locked: after the link is up, the first status stamped after the last stale one
        # with the output fully faded in again
        after = np.flatnonzero((t >= t_up) & ~stale & (fade >= 1.0))
        late_stale = np.flatnonzero((t >= t_down) & stale)
        if late_stale.size:
            after = after[after > late_stale[-1]]
        if after.size:
            out["relocked_at_s"] = float(t[after[0]])
            out["relock_after_link_up_s"] = float(t[after[0]] - t_up)
        out["stale_events"] = int(np.asarray(st["stale_events"])[-1])
    cmd = run.topics.get(CMD_VIBRATION)
    if cmd is not None and len(cmd.t) > 1:
        steps = np.unique(np.asarray(cmd["step"], np.int64))
        span = int(steps[-1] - steps[0] + 1)
        out["missing_command_steps"] = span - int(steps.size)
    return out


def _plant_story(run, t_down: float, t_up: float, missed_command: str) -> dict:
    """What the plant received in [t_down, t_up): the steps of each kind (module doc)."""
    app = run.topics.get(CMD_APPLIED)
    out: dict = {"missed_command": missed_command, "steps": None, "fresh_steps": None,
                 "held_or_advanced_steps": None, "stale_fade_steps": None}
    if app is None or not len(app.t):
        return out
    t = np.asarray(app.t, float)
    inside = (t >= t_down) & (t < t_up)
    steps = np.asarray(app["step"], np.int64)[inside]
    stale = np.asarray(app["stale_hold"], bool)[inside]
    vib = run.topics.get(CMD_VIBRATION)
    got = (np.isin(steps, np.asarray(vib["step"], np.int64)) if vib is not None
           else np.zeros(steps.size, bool))
    out.update(steps=int(steps.size), fresh_steps=int(np.count_nonzero(got & ~stale)),
               stale_fade_steps=int(np.count_nonzero(stale)),
               held_or_advanced_steps=int(np.count_nonzero(~got & ~stale)))
    return out


def _window_axes(run, result: dict, t0: float, length_s: float, rule: str):
    """``(window, axes, judged name, warnings)`` of whole revolutions from ``t0``, against
    the run's "before" window; window None when the run or the before window is short."""
    before = result["windows"]["before"]
    warnings: list = []
    judged, sensed = judged_series(run, warnings, prefer_truth=result.get("judged_on") == "truth")
    omega, n_blades, psi0 = rotor_reference(run, warnings)
    rev = 2 * math.pi / omega
    n_rev = int(math.floor(length_s / rev + 1e-9))
    t1 = t0 + n_rev * rev
    if before is None or n_rev < 1 or t1 > min(judged.t_end, sensed.t_end):
        return None, None, judged.name, warnings
    win = Windows(before=tuple(before), after=(t0, t1), t_on=result.get("switch_on_s"),
                  settle_s=None, settle_rule=rule, revolution_s=rev, n_rev_after=n_rev)
    axes = axis_levels(judged, sensed, win, n_blades * omega, n_blades * psi0, warnings)
    return [t0, t1], {ax: {k: v for k, v in e.items() if k != "sensed"}
                      for ax, e in axes.items()}, judged.name, warnings


def link_returned(run, result: dict, hil: dict, *, delay_s: float = 1.0,
                  length_s: float = 1.0, missed_command: str = "hold") -> dict:
    """The "after the link returned" window of ``run`` (the result of analyze() beside it).

    Parameters
    ----------
    run : RunData
        The recorded run.
    result : dict
        ``analysis.analyze(run)``: its "before" window is the reference, its
        ``clock_mode``, ``judged_on`` and ``switch_on_s`` are read.
    hil : dict
        run.json ``hil`` (``link_events``, run time [s]).
    delay_s, length_s : float
        The window starts ``delay_s`` after the link came up and lasts ``length_s`` [s]
        (floored to whole revolutions).
    missed_command : {'hold', 'advance_nrev'}
        The simulator's stale-command policy (``actuation.missed_command``), named in
        ``during_outage``.

    Returns
    -------
    dict
        ``window`` [t0, t1] [s] or None, ``link_down_s``, ``link_up_s``, ``delay_s``,
        ``axes`` {axis: {attenuation_db, n_rev_after, floor_limited, ...}} or None,
        ``controller`` and ``during_outage`` (see module doc), ``judged_on``, ``note``.
        Without a down and an up event, or in lockstep, only the first five and a
        ``note`` saying why there is no window.

    Raises
    ------
    KeyError
        If a link event lacks ``link`` or ``run_time_s``, or (realtime runs) the run lacks
        the RotorState or accelerometer topic.
    ValueError
        If the rotor reference or the sensed channel is unusable
        (:func:`.channels.rotor_reference`, :func:`.channels.sensed_series`).
    """
    t_down, t_up = _events(hil)
    clock = result.get("clock_mode")
    entry: dict = {"link_down_s": t_down, "link_up_s": t_up, "delay_s": delay_s,
                   "window": None, "axes": None, "note": None}
    if t_up is None or t_down is None:
        entry["note"] = "the link was not pulled and restored in this run"
        return entry
    if clock != "realtime":
        entry["note"] = ("lockstep: run time is wall time and the simulated time at the link "
                         "events is not known to the orchestrator: no window (an outage "
                         "shorter than lockstep_timeout_s only pauses the lockstep run)")
        return entry
    entry["controller"] = _controller_story(run, t_down, t_up)
    plant = _plant_story(run, t_down, t_up, missed_command)
    ow, oaxes, _, _ = _window_axes(run, result, t_down, t_up - t_down, "link down")
    plant["window"], plant["axes"] = ow, oaxes
    entry["during_outage"] = plant
    t0 = t_up + delay_s
    win, axes, judged_name, warnings = _window_axes(run, result, t0, length_s,
                                                    "link up + delay")
    if win is None:
        entry["note"] = (f"the run ends before {t0:.3f} + {length_s:g} s (or has no before "
                         "window): no window")
        return entry
    entry["window"] = win
    entry["axes"] = axes
    entry["judged_on"] = judged_name
    if warnings:
        entry["note"] = "; ".join(warnings)
    return entry


def _seconds(v) -> str:
    return "never" if v is None else f"{float(v):.3f} s"


def format_link_returned(entry: dict) -> str:
    """One paragraph for the console and report.md.

    Parameters
    ----------
    entry : dict
        A result of :func:`link_returned`.

    Returns
    -------
    str
        The link times, then either the note (no window) or the headline attenuations,
        the re-lock time, the minimum fade, the lost command steps and the outage.
    """
    head = (f"link down at {entry['link_down_s']} s, up at {entry['link_up_s']} s (run time)")
    if entry.get("axes") is None:
        return f"{head}: {entry.get('note')}"
    w = entry["window"]
    from .report import attenuation_text    # the analysis's own headline text
    att = ", ".join(f"{ax} {attenuation_text(e)}" for ax, e in entry["axes"].items()
                    if ax in ("w_dot", "p_dot", "q_dot") and e["attenuation_db"] is not None)
    c = entry.get("controller") or {}
    return (f"{head}; after the link returned [{w[0]:.3f}, {w[1]:.3f}) s, {entry['judged_on']}: "
            f"{att} dB; controller re-locked {_seconds(c.get('relock_after_link_up_s'))} after link up, "
            f"fade min from link down to 1 s after up {c.get('fade_min_down_to_up_plus_1s')}, "
            f"{c.get('missing_command_steps')} command steps lost on the link"
            + _outage_text(entry.get("during_outage")))


def _outage_text(d: dict | None) -> str:
    """The outage itself: what the plant received, and the attenuation in it."""
    if not d or d.get("steps") is None:
        return ""
    from .report import attenuation_text
    att = ", ".join(f"{ax} {attenuation_text(e)}" for ax, e in (d.get("axes") or {}).items()
                    if ax in ("w_dot", "p_dot", "q_dot") and e["attenuation_db"] is not None)
    return (f". During the outage the plant received, of {d['steps']} steps: "
            f"{d['fresh_steps']} a fresh command, {d['held_or_advanced_steps']} a missed one "
            f"({d['missed_command']}), {d['stale_fade_steps']} a stale fade"
            + (f"; attenuation in the outage [{d['window'][0]:.3f}, {d['window'][1]:.3f}) s: "
               f"{att} dB" if d.get("window") else "; the outage is shorter than a revolution"))
