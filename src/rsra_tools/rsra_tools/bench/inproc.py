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


def main(argv=None) -> int:
    """``python -m rsra_tools.bench.inproc [DURATION [SCENARIO [REPEATS]]]`` (default 20 hover
    3): the compiled loop and the Python loop back to back, REPEATS times; medians printed
    with the load average."""
    import os
    import sys
    import numpy as np
    args = sys.argv[1:] if argv is None else argv
    dur = float(args[0]) if args else 20.0
    scenario = args[1] if len(args) > 1 else "hover"
    reps = int(args[2]) if len(args) > 2 else 3
    load0 = os.getloadavg()[0]
    bench_inproc(0.1, scenario)                     # kernels compiled or loaded, trim cached
    rows: dict[str, list] = {"auto": [], "python": []}
    for _ in range(reps):
        for lp in rows:
            rows[lp].append(bench_inproc(dur, scenario, loop=lp))
    for lp, rs in rows.items():
        print(f"{scenario} {dur:g} s, {rs[0]['loop']}: "
              f"{np.median([r['rtf'] for r in rs]):.1f}x wall, "
              f"{np.median([r['cpu_rtf'] for r in rs]):.1f}x CPU "
              f"({1e6 * np.median([r['cpu_s'] / r['steps'] for r in rs]):.1f} us CPU a step)")
    ratio = np.median([a["cpu_s"] / a["steps"] / (b["cpu_s"] / b["steps"])
                       for a, b in zip(rows["python"], rows["auto"])])
    print(f"back to back, CPU per step python / auto: {ratio:.1f} "
          f"(load average {load0:.1f} -> {os.getloadavg()[0]:.1f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
