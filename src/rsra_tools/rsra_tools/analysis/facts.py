"""Run facts beside the levels: simulator and controller status, JSON cleaning."""
from __future__ import annotations

import math

import numpy as np

from rsra_common.interfaces import CONTROLLER_STATUS as CTRL_STATUS, SIM_STATUS


def clean(x):
    """A JSON-safe copy: numpy scalars to Python, non-finite floats to None.

    Parameters
    ----------
    x : object
        Nested dicts, lists and tuples of scalars (keys become str; tuples become lists).

    Returns
    -------
    object
        Other types (strings, None, arrays) are returned as they are.
    """
    if isinstance(x, dict):
        return {str(k): clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    return x


def sim_facts(run, warnings) -> dict | None:
    """The simulator's last status: clock mode, rate and timing counters.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData
    warnings : list of str
        Appended with a note if the status topic is missing or the divergence guard fired.

    Returns
    -------
    dict or None
        The fields of the last ``/rsra/sim/status`` message (None for a field the message
        lacks); None without the topic.
    """
    if SIM_STATUS not in run.topics:
        warnings.append('no /rsra/sim/status: clock mode and timing facts unknown')
        return None
    last = run.topics[SIM_STATUS].last
    sim = {k: getattr(last, k, None) for k in (
        'clock_mode', 'step_rate_hz', 'lockstep_timeouts', 'deadline_misses',
        'rejected_commands', 'stale_commands', 'latency_p99_us', 'diverged', 'message',
        'command_age_0', 'command_age_1', 'command_age_2plus')}
    if sim.get('diverged'):
        warnings.append(f'simulator divergence guard fired: {sim.get("message")}')
    return sim


def controller_facts(run) -> dict | None:
    """The controller's status summary: mode, step counts of its flags, compute time.

    Parameters
    ----------
    run : rsra_tools.bag.containers.RunData

    Returns
    -------
    dict or None
        ``mode``; ``<flag>_steps`` (count of steps with the flag set);
        ``stale_events``/``nonfinite_events`` (last value); median and max
        ``compute_time_us``; only the fields the topic has. None without the controller
        status topic.
    """
    if CTRL_STATUS not in run.topics:
        return None
    cs = run.topics[CTRL_STATUS]
    ctrl = {'mode': getattr(cs.last, 'mode', None)}
    for k in ('saturated', 'rate_limited', 'stale', 'nonfinite_input'):
        if k in cs.fields:
            ctrl[f'{k}_steps'] = int(np.count_nonzero(cs[k]))
    for k in ('stale_events', 'nonfinite_events'):
        if k in cs.fields:
            ctrl[k] = int(cs[k][-1])
    if 'compute_time_us' in cs.fields:
        ctrl['compute_time_us_median'] = float(np.median(cs['compute_time_us']))
        ctrl['compute_time_us_max'] = float(np.max(cs['compute_time_us']))
    return ctrl
