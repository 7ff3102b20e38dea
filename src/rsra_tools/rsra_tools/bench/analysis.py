"""``rsra analyze``'s core on a recorded-format run against a plain rosbags read of it."""
from __future__ import annotations

import time
from pathlib import Path


def bench_analysis(workdir: Path, duration_s: float) -> dict:
    """Time ``rsra analyze``'s core on a recorded-format run against a plain rosbags read of it.

    Parameters
    ----------
    workdir : pathlib.Path
        Existing directory; the hover run is written to ``workdir/analysis-bag``.
    duration_s : float
        Simulated duration of the in-process hover run [s].

    Returns
    -------
    dict
        ``duration_s``, ``messages`` (read), ``plain_read_s``, ``analyze_s`` (read and analyse)
        [s] and ``ratio`` (``analyze_s / plain_read_s``).
    """
    from rsra_tools.analysis import analyze
    from rsra_tools.bag.read import plain_read, read_run
    from rsra_tools.runs.inproc import run_inproc, write_bag
    from rsra_tools.runs.scenario import load_scenario
    bag = workdir / "analysis-bag"
    write_bag(bag, run_inproc(load_scenario("hover", duration_s=duration_s)))
    t0 = time.perf_counter()
    n = plain_read(bag)
    t_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    analyze(read_run(bag))
    t_an = time.perf_counter() - t0
    return {"duration_s": duration_s, "messages": n, "plain_read_s": t_plain,
            "analyze_s": t_an, "ratio": t_an / t_plain}
