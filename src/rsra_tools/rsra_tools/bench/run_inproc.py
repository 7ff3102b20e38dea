"""``rsra run --inproc`` end to end, with its bag, as a user runs it.

Two figures per repeat:

* ``run_inproc_rtf``: ``rsra run --inproc --no-analyze --duration LONG`` minus the same with
  ``--duration SHORT`` (start-up, imports, controller design and trim cancel): the simulated
  seconds added over the wall seconds they added; ``run_inproc_cpu_rtf`` the same over CPU
  seconds (the process's rusage, which a loaded machine inflates less than the wall clock).
  With the compiled loop a 40-s hover adds ~0.2 s of CPU to ~2 s of start-up that scatters
  by +-0.4 s under load, so the default pair is 120 s minus 4 s;
* ``run_inproc_bag_pct``: in this process, the CPU time :func:`rsra_tools.runs.inproc.write_bag`
  adds from SHORT to LONG seconds as a share of what the run and the bag together add (the
  same difference: the bag's fixed costs, ``metadata.yaml`` and the connections, cancel as
  the start-up does end to end), after a 10-step run and bag that leave imports and the
  typestore out.
"""
from __future__ import annotations

import resource
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["bench_run_inproc", "bag_share"]


def _timed_run(out: Path, duration_s: float, scenario: str) -> tuple[float, float]:
    """(wall, CPU) seconds of one ``rsra run --inproc --no-analyze`` process."""
    from rsra_tools.runs.orchestrate import die_with_parent
    cmd = [sys.executable, "-m", "rsra_tools.cli", "run", "--inproc", "--no-analyze",
           "--scenario", scenario, "--duration", f"{duration_s:g}", "--out", str(out)]
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=die_with_parent)
    wall = time.monotonic() - t0
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise RuntimeError(f"rsra run --inproc failed ({p.returncode}):\n{p.stderr[-2000:]}")
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    return wall, cpu


def _run_and_bag_cpu(duration_s: float, scenario: str) -> tuple[float, float]:
    """(run_inproc, write_bag) CPU seconds of one in-process run with its bag."""
    import shutil
    import tempfile
    from rsra_tools.runs.inproc import run_inproc, write_bag
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario(scenario, duration_s=duration_s)
    tmp = tempfile.mkdtemp(prefix="rsra-bench-bag-")
    try:
        c0 = time.process_time()
        r = run_inproc(sc)
        c1 = time.process_time()
        write_bag(Path(tmp) / "bag", r)
        c2 = time.process_time()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return c1 - c0, c2 - c1


def bag_share(long_s: float, short_s: float, scenario: str = "hover") -> float | None:
    """The CPU ``write_bag`` adds from ``short_s`` to ``long_s`` as a share of what run + bag add.

    Measured in this process, after a 10-step run and bag that leave imports, typestore and
    kernels out.

    Parameters
    ----------
    long_s, short_s : float
        Simulated durations of the two in-process runs [s].
    scenario : str
        Scenario name or YAML path.

    Returns
    -------
    float or None
        Percentage; None when run + bag add no CPU (not positive).
    """
    _run_and_bag_cpu(0.02, scenario)              # imports, typestore, kernels: left out
    run_s, bag_s = _run_and_bag_cpu(short_s, scenario)
    run_l, bag_l = _run_and_bag_cpu(long_s, scenario)
    total = (run_l + bag_l) - (run_s + bag_s)
    return 100.0 * (bag_l - bag_s) / total if total > 0 else None


def bench_run_inproc(workdir: Path, long_s: float, short_s: float,
                     scenario: str = "hover") -> dict:
    """One repeat: the long-minus-short real-time factors of ``rsra run --inproc`` and the bag's share.

    Parameters
    ----------
    workdir : pathlib.Path
        Directory for the two runs (created if missing; each removed after timing).
    long_s, short_s : float
        Simulated durations of the two runs [s].
    scenario : str
        Scenario name or YAML path.

    Returns
    -------
    dict
        ``run_inproc_rtf`` (added simulated over added wall seconds), ``run_inproc_cpu_rtf``
        (over added CPU seconds), each None when the longer run added none, and
        ``run_inproc_bag_pct`` (:func:`bag_share`).

    Raises
    ------
    RuntimeError
        If a run exits non-zero.
    """
    import shutil
    workdir.mkdir(parents=True, exist_ok=True)
    n = len(list(workdir.glob("*")))
    times = {}
    for tag, dur in (("short", short_s), ("long", long_s)):
        out = workdir / f"{tag}-{n}"
        times[tag] = _timed_run(out, dur, scenario)
        shutil.rmtree(out, ignore_errors=True)    # a 120-s bag is ~110 MB
    dt = long_s - short_s

    def rtf(extra_s):       # None when start-up scatter swallowed the longer run's extra
        return dt / extra_s if extra_s > 0 else None
    return {"run_inproc_rtf": rtf(times["long"][0] - times["short"][0]),
            "run_inproc_cpu_rtf": rtf(times["long"][1] - times["short"][1]),
            "run_inproc_bag_pct": bag_share(long_s, short_s, scenario)}


def main(argv=None) -> int:
    """``python -m rsra_tools.bench.run_inproc [LONG SHORT [SCENARIO]]`` (default 120 4 hover):
    one repeat, printed with the load average."""
    import os
    import tempfile
    args = sys.argv[1:] if argv is None else argv
    long_s = float(args[0]) if args else 120.0
    short_s = float(args[1]) if len(args) > 1 else 4.0
    scenario = args[2] if len(args) > 2 else "hover"
    load0 = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="rsra-bench-run-") as tmp:
        r = bench_run_inproc(Path(tmp), long_s, short_s, scenario)
    print(f"rsra run --inproc {scenario}, {long_s:g} s minus {short_s:g} s: "
          + ", ".join(f"{k} {v:.1f}" if v is not None else f"{k} -" for k, v in r.items())
          + f" (load average {load0:.1f} -> {os.getloadavg()[0]:.1f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
