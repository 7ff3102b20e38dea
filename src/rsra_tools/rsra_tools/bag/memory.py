"""An in-process run as analysis input, without writing a bag (sweeps: one case per process).

:func:`run_data` turns :class:`rsra_tools.runs.inproc.RunArrays` into the
:class:`rsra_tools.bag.read.RunData` that :func:`rsra_tools.bag.read.read_run` would return for
the bag :func:`rsra_tools.runs.inproc.write_bag` writes from it: the same topics, stamps and
numeric fields the analysis reads, so ``analyze(run_data(r))`` equals
``analyze(read_run(write_bag(dir, r)))`` (tested) at a fraction of the cost. A truth topic
is included when the run arrays carry one (``truth_samples`` (n, M, 6), ``truth_mean``,
``truth_velocity``, stamped t_k), as the recorder would write it.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rsra_common import interfaces

from rsra_tools.bag.read import RunData, TopicData

__all__ = ["run_data"]

def _cmd_topic(t, u, flags=None) -> TopicData:
    f = {name: u[:, i] for i, name in enumerate(interfaces.COMMAND_FIELDS)}
    if flags is not None:
        f.update(saturated=flags[:, 0].astype(bool), rate_limited=flags[:, 1].astype(bool),
                 stale_hold=flags[:, 2].astype(bool))
    return TopicData(interfaces.TOPICS[interfaces.CMD_APPLIED], t, f)


def run_data(r) -> RunData:
    """The ``RunData`` that reading the bag of in-process run ``r`` would give, without a bag.

    Parameters
    ----------
    r : rsra_tools.runs.inproc.RunArrays
        A finished in-process run: its first ``r.steps`` steps are used, stamped
        ``k * period_ns`` [s]. Optional parts (``sas``, ``vibration``, ``truth_samples``,
        ``command_age``) give their topics or fields only when present.

    Returns
    -------
    RunData
        Path ``"<in-process>"``, topics accel, rotor state, applied command, [SAS command,
        vibration command and controller status], [truth], and one simulator status
        message; ``received`` None, not truncated, decoder ``"memory"`` for every topic.
    """
    n = r.steps
    t = np.arange(n) * (r.period_ns * 1e-9)
    topics = {}
    acc = {name: r.accel[:n, i] for i, name in enumerate(interfaces.ACCEL_FIELDS)}
    topics[interfaces.ACCEL] = TopicData(interfaces.TOPICS[interfaces.ACCEL], t, acc)
    topics[interfaces.ROTOR_STATE] = TopicData(interfaces.TOPICS[interfaces.ROTOR_STATE], t, {
        "azimuth": r.azimuth[:n], "omega": r.omega[:n],
        "n_blades": np.full(n, r.n_blades), "mbc": r.mbc[:n], "mbc_rate": r.mbc_rate[:n]})
    topics[interfaces.CMD_APPLIED] = _cmd_topic(t, r.applied[:n], r.applied_flags[:n])
    if r.sas is not None:
        topics[interfaces.CMD_SAS] = _cmd_topic(t, r.sas[:n])
    if r.vibration is not None:
        topics[interfaces.CMD_VIBRATION] = _cmd_topic(t, r.vibration[:n], r.vib_flags[:n])
        fl = r.vib_flags[:n]
        last = SimpleNamespace(mode=r.mode)
        topics[interfaces.CONTROLLER_STATUS] = TopicData(interfaces.TOPICS[interfaces.CONTROLLER_STATUS], t, {
            "enabled": r.vib_switched_on[:n].astype(bool), "fade": r.vib_fade[:n],
            "filter_states": r.vib_filters[:n], "saturated": fl[:, 0].astype(bool),
            "rate_limited": fl[:, 1].astype(bool), "stale": fl[:, 2].astype(bool),
            "nonfinite_input": np.zeros(n, bool), "stale_events": np.zeros(n, np.int64),
            "nonfinite_events": np.zeros(n, np.int64), "compute_time_us": np.zeros(n)},
            last=last)
    samples = getattr(r, "truth_samples", None)
    if samples is not None:
        M = samples.shape[1]
        f = {name: samples[:n, :, i] for i, name in enumerate(interfaces.ACCEL_FIELDS)}
        f.update(mean=r.truth_mean[:n], velocity=r.truth_velocity[:n],
                 points=np.full(n, M), sample_period_s=np.full(n, r.period_ns * 1e-9 / M))
        topics[interfaces.TRUTH] = TopicData(interfaces.TRUTH_TYPE, t, f)
    ts = max(n - 1, 0) * r.period_ns * 1e-9
    sim_last = SimpleNamespace(
        clock_mode="inproc-lockstep", step_rate_hz=1e9 / r.period_ns, lockstep_timeouts=0,
        deadline_misses=0, rejected_commands=0, stale_commands=0, latency_p99_us=0.0,
        diverged=bool(r.diverged), message=r.diverged, step=n)
    age = getattr(r, "command_age", (0, 0, 0))
    sim_last.command_age_0, sim_last.command_age_1, sim_last.command_age_2plus = age
    topics[interfaces.SIM_STATUS] = TopicData(interfaces.TOPICS[interfaces.SIM_STATUS], np.array([ts]),
                                      {"diverged": np.array([bool(r.diverged)])}, last=sim_last)
    messages = {tp: len(td.t) for tp, td in topics.items()}
    messages[interfaces.CLOCK] = n
    return RunData(path="<in-process>", topics=topics, messages=messages, received=None,
                   truncated=False, warnings=[], decoder={tp: "memory" for tp in topics})
