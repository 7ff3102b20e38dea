"""The live view's derived channels for a recorded run, as an MCAP beside its bag.

``rsra analyze BAG --foxglove`` computes what ``--live`` streams (:mod:`.derived`: the N/rev
envelopes per revolution, the command N/rev, the status) from the bag, in step order with
the same code, and writes them to ``<run>/foxglove.mcap`` (foxglove-sdk's MCAP writer; JSON
messages with JSON schemas, log time = simulation time). Opened together with the bag in
Foxglove, the live layout's envelope panels then work on a recording.

With ``prefix`` (e.g. ``/a``) every topic is written under it, plus a per-step JSON copy of
the accelerations (sensed, and the truth mean over the step) and of the controller's command
(``<prefix>/rsra/live/accel``, ``<prefix>/rsra/live/command``), so two runs written with
``/a`` and ``/b`` open side by side in the comparison layout without clashing topic names.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rsra_common import interfaces

from . import derived as D

__all__ = ["derived_messages", "write_foxglove_mcap", "foxglove_path", "ACCEL_COPY",
           "COMMAND_COPY"]

ACCEL_COPY = "/rsra/live/accel"
COMMAND_COPY = "/rsra/live/command"
_NUM = {"type": "number"}
_COPY_SCHEMAS = {
    ACCEL_COPY: {"title": "rsra_live.Accel", "type": "object", "properties": {
        "step": {"type": "integer"},
        "sensed": {"type": "object", "properties": {a: _NUM for a in interfaces.ACCEL_FIELDS}},
        "truth_mean": {"type": "object", "properties": {a: _NUM for a in interfaces.ACCEL_FIELDS}}}},
    COMMAND_COPY: {"title": "rsra_live.Command", "type": "object", "properties": {
        "step": {"type": "integer"}, "enabled": {"type": "boolean"},
        **{c: _NUM for c in interfaces.CONTROL_NAMES}}},
}


def derived_messages(run, limits=None) -> list:
    """The derived channels of a recorded run, as the live server would have published them.

    The run is fed in 50-ms slices in step order; traces are left out.

    Parameters
    ----------
    run : rsra_tools.bag.read.RunData
        With accel and rotor state topics (truth and vibration command optional).
    limits : sequence of 4 float, optional
        The controller's authority per channel [rad].

    Returns
    -------
    list of (int, str, dict)
        ``(log_time_ns, topic, message)`` in order.
    """
    from rsra_tools.analysis import switch_on_time
    d = D.Derived(limits)
    rs = run.topics[interfaces.ROTOR_STATE]
    acc = run.topics[interfaces.ACCEL]
    tr = run.topics.get(interfaces.TRUTH)
    cmd = run.topics.get(interfaces.CMD_VIBRATION)
    t_on = switch_on_time(run)
    out: list = []
    # one revolution of steps at a time, in step order (what the server sees, batched)
    t_acc = np.asarray(acc.t, float)
    ya = np.column_stack([acc[a] for a in interfaces.ACCEL_FIELDS])
    edges = np.arange(0.0, t_acc[-1] + 0.1, 0.05)
    i_rot = 0
    for t0, t1 in zip(edges[:-1], edges[1:]):
        while i_rot < len(rs.t) and rs.t[i_rot] < t1:
            d.rotor(float(rs.t[i_rot]), float(rs["azimuth"][i_rot]), float(rs["omega"][i_rot]),
                    int(rs["n_blades"][i_rot]))
            i_rot += 1
        if t_on is not None and t_on < t1:
            d.controller(t_on, True)
        msgs = []
        if tr is not None:
            m = (tr.t >= t0) & (tr.t < t1)
            if m.any():
                s = np.stack([tr[a][m] for a in interfaces.ACCEL_FIELDS], axis=-1)
                msgs += d.truth(np.flatnonzero(m), tr.t[m], s, tr["sample_period_s"][m])
        m = (t_acc >= t0) & (t_acc < t1)
        if m.any():
            msgs += d.sensed(np.flatnonzero(m), t_acc[m], ya[m])
        if cmd is not None:
            m = (cmd.t >= t0) & (cmd.t < t1)
            if m.any():
                msgs += d.command(cmd.t[m], np.column_stack([cmd[f][m] for f in interfaces.COMMAND_FIELDS]))
        ns = int(round(d.t * 1e9))
        out += [(ns, topic, msg) for topic, msg in msgs if topic != D.TRACES]
    return out


def foxglove_path(bag, prefix: str = "") -> Path:
    """``foxglove.mcap`` (``foxglove-a.mcap`` for prefix ``/a``) beside the bag.

    Parameters
    ----------
    bag : path
        A bag directory or a bare ``.mcap`` file.
    prefix : str
        Topic prefix (``""`` or like ``/a``); its slashes become dashes in the name.

    Returns
    -------
    Path
        In the bag's (resolved) parent directory.
    """
    b = Path(bag)
    name = "foxglove" + (f"-{prefix.strip('/').replace('/', '-')}" if prefix else "") + ".mcap"
    return b.resolve().parent / name


def write_foxglove_mcap(run, path, prefix: str = "", limits=None) -> Path:
    """Write the derived channels (and, with ``prefix``, the per-step copies) to ``path``.

    Parameters
    ----------
    run : rsra_tools.bag.read.RunData
        As :func:`derived_messages`.
    path : path
        The MCAP file, overwritten if it exists.
    prefix : str
        ``""``, or a topic prefix like ``/a`` (then the accel and command copies too).
    limits : sequence of 4 float, optional
        The controller's authority per channel [rad].

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        A ``prefix`` that does not start with ``/`` or ends with ``/``.
    """
    import foxglove
    if prefix and (not prefix.startswith("/") or prefix.endswith("/")):
        raise ValueError(f"prefix must look like /a, got {prefix!r}")
    path = Path(path)
    msgs = derived_messages(run, limits)
    ctx = foxglove.Context()
    schemas = {t: s for t, s in D.DERIVED_TOPICS.items() if t not in (D.TRACES, D.LINK)}
    if prefix:
        schemas.update(_COPY_SCHEMAS)
    with foxglove.open_mcap(str(path), allow_overwrite=True, context=ctx):
        ch = {t: foxglove.Channel(prefix + t, schema=s, context=ctx) for t, s in schemas.items()}
        last = 0
        for ns, topic, msg in msgs:
            ch[topic].log(msg, log_time=ns)
            last = max(last, ns)
        if prefix:
            _copies(run, ch)
    return path


def _copies(run, ch) -> None:
    acc = run.topics[interfaces.ACCEL]
    tr = run.topics.get(interfaces.TRUTH)
    tm = None
    if tr is not None and "mean" in tr.fields:
        tm = {float(t): row for t, row in zip(tr.t, np.asarray(tr["mean"], float))}
    for k, t in enumerate(acc.t):
        msg = {"step": k, "sensed": {a: float(acc[a][k]) for a in interfaces.ACCEL_FIELDS}}
        row = None if tm is None else tm.get(float(t))
        if row is not None:
            msg["truth_mean"] = dict(zip(interfaces.ACCEL_FIELDS, map(float, row)))
        ch[ACCEL_COPY].log(msg, log_time=int(round(float(t) * 1e9)))
    cmd = run.topics.get(interfaces.CMD_VIBRATION)
    st = run.topics.get(interfaces.CONTROLLER_STATUS)
    on = None if st is None else {float(t): bool(e) for t, e in zip(st.t, st["enabled"])}
    if cmd is not None:
        for k, t in enumerate(cmd.t):
            msg = {"step": k, **{c: float(cmd[f][k]) for c, f in zip(interfaces.CONTROL_NAMES, interfaces.COMMAND_FIELDS)}}
            if on is not None:
                msg["enabled"] = on.get(float(t), False)
            ch[COMMAND_COPY].log(msg, log_time=int(round(float(t) * 1e9)))
