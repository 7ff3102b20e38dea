"""The simulator, SAS and controller cores coupled in one process, no bag: steps/s and
real-time factors, on the wall clock and on CPU time, and which loop ran."""
from __future__ import annotations

__all__ = ["bench_inproc"]


def bench_inproc(duration_s: float, scenario: str = "hover", loop: str = "auto") -> dict:
    """One in-process run of ``scenario`` for ``duration_s`` [s] without rows.

    Parameters
    ----------
    duration_s : float
    scenario : str
    loop : {"auto", "python", "compiled"}
        ``rsra_tools.runs.inproc.run_inproc``'s loop ("auto": compiled when it serves).

    Returns
    -------
    dict
        ``steps``, ``wall_s``, ``cpu_s`` (the loop's process CPU time), ``steps_per_s``,
        ``rtf`` (simulated / wall seconds), ``cpu_rtf`` (simulated / CPU seconds), ``loop``
        (which loop ran).
    """
    from rsra_tools.runs.inproc import run_inproc
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario(scenario, duration_s=duration_s)
    r = run_inproc(sc, record=False, loop=loop)
    sim_s = r.steps / sc.step_rate_hz
    return {"steps": r.steps, "wall_s": r.wall_s, "cpu_s": r.cpu_s,
            "steps_per_s": r.steps / r.wall_s, "rtf": sim_s / r.wall_s,
            "cpu_rtf": sim_s / r.cpu_s if r.cpu_s > 0 else None, "loop": r.loop}
