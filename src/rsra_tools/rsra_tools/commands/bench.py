"""``rsra bench [--json] [--quick] [--repeats N]``: how fast and how steady the loop runs.

Every figure is measured ``--repeats`` times (default 3); the middleware baseline
(ping-pong) is measured in each repeat right before the graph runs it is compared
with, and every ratio (steps per ping-pong round trip, controller cost over the
echo) is taken within one repeat. Reported: the median over the repeats and the
range (min-max); the goals are judged on the median. Measured on this machine:

* ``pingpong``: a bare rclpy round trip between two processes (the middleware
  floor of one lockstep step, which needs at least one round trip);
* ``lockstep_500hz`` / ``lockstep_1khz``: the full graph (simulator, SAS,
  controller as separate processes) in lockstep; steps per second and
  real-time factor, and the ratio of step rate to ping-pong rate;
* ``realtime_500hz``: the same graph paced to the wall clock: step-start
  jitter p50/p99/max and missed deadlines;
* ``inproc``: the same cores coupled in one process (no bag);
* ``run_inproc``: ``rsra run --inproc`` end to end with its bag (40 s minus 4 s), and the
  bag's share of its CPU time;
* ``control_law``: one supervised controller step, median and p99 [us];
* ``control_law_estimator``: the same with the rotor-state estimator (``estimated_rotor``)
  and azimuth-synchronous filters;
* ``inproc_blade_element`` / ``lockstep_blade_element``: the blade-element plant in process
  and in the lockstep graph;
* ``main_job_s``: wall time of ``rsra run`` (hover, 4 s, recorded and analysed);
* ``live``: ``rsra run`` lockstep (recorded) without and with ``--live`` and a client reading
  every channel, back to back in each repeat; their real-time factors and the ratio
  (``--live-only`` measures just this pair);
* ``sweep``: ``rsra sweep`` cases per minute on the linear plant (hover 4 s, FS-LQR and
  HHC, random rotor speed), on the local process pool and on a Dask LocalCluster
  (2 worker processes) through ``--scheduler``.
"""
from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
from pathlib import Path
from typing import Any

from rsra_tools.console import say


def add_arguments(parser) -> None:
    """Add the ``rsra bench`` options to ``parser``.

    Options: ``--json``, ``--quick`` (short runs: a smoke test), ``--realtime-s S`` (real-time
    run; default 30), ``--lockstep-s S`` (simulated duration of each lockstep run; default 10),
    ``--skip-main-job`` (no ``rsra run`` timing), ``--skip-sweep``, ``--skip-hil`` (no
    one-host-against-two comparison, which needs root), ``--skip-blade-element``,
    ``--repeats N`` (default 3; ``--quick``: 1), ``--skip-live`` (no ``rsra run --live`` pair),
    ``--live-only`` (only that pair).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test of the bench)")
    parser.add_argument("--realtime-s", type=float, default=30.0, metavar="S",
                        help="duration of the real-time run [s] (default 30)")
    parser.add_argument("--lockstep-s", type=float, default=10.0, metavar="S",
                        help="simulated duration of each lockstep run [s] (default 10)")
    parser.add_argument("--skip-main-job", action="store_true", help="do not time `rsra run`")
    parser.add_argument("--skip-sweep", action="store_true", help="do not time `rsra sweep`")
    parser.add_argument("--skip-hil", action="store_true",
                        help="do not compare one host with two (--hil netns; needs root)")
    parser.add_argument("--skip-blade-element", action="store_true",
                        help="do not time the blade-element plant")
    parser.add_argument("--repeats", type=int, metavar="N",
                        help="repeats of every figure (default 3; --quick: 1)")
    parser.add_argument("--skip-live", action="store_true",
                        help="do not time `rsra run --live` against `rsra run`")
    parser.add_argument("--live-only", action="store_true",
                        help="only the --live pair (rsra run lockstep with and without --live)")


def run(args) -> int:
    """``rsra bench``: the benchmarks in repeats, medians against their goals.

    Parameters
    ----------
    args : argparse.Namespace
        The options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0, 2 for a bad option, 128 + the signal when interrupted.
    """
    from rsra_tools.bench.suite import ROWS, goal_status, one_repeat, summarize
    from rsra_tools.runs.orchestrate import isolated_env, pick_domain_id, stop_signals
    quick = args.quick
    # the live view's rate ratio is judged on the median of >= 9 repeats (bench.suite)
    default_rep = 1 if quick else (9 if args.live_only else 3)
    n_rep = args.repeats if args.repeats is not None else default_rep
    if n_rep < 1:
        print("rsra bench: --repeats must be >= 1", file=sys.stderr)
        return 2
    lock_s = 2.0 if quick else args.lockstep_s
    rt_s = 3.0 if quick else args.realtime_s
    env = isolated_env(pick_domain_id())
    machine: dict[str, Any] = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
               "python": platform.python_version(), "rmw": env.get("RMW_IMPLEMENTATION"),
               "load_avg_at_start": list(os.getloadavg())}
    repeats = []
    try:
        with stop_signals() as fired, tempfile.TemporaryDirectory(prefix="rsra-bench-") as tmp:
            for i in range(n_rep):
                say(args.json, f"repeat {i + 1} of {n_rep}:")
                repeats.append(one_repeat(args, env, Path(tmp), quick, lock_s, rt_s))
    except KeyboardInterrupt:
        sig = fired[0] if fired else 2
        print(f"rsra bench: stopped by signal {sig}; its nodes are stopped", file=sys.stderr)
        return 128 + sig
    machine["load_avg_at_end"] = list(os.getloadavg())
    summary = summarize(repeats)
    goals = goal_status(summary, args)
    if args.json:
        flat = {k: v["median"] for k, v in summary.items()}
        json.dump({**flat, "summary": summary, "goals": goals, "repeats": repeats,
                   "machine": machine}, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(f"rsra bench on {machine['cpus']} cores ({machine['processor']}), {machine['rmw']}; "
          f"{n_rep} repeat(s), median (min - max); load average "
          f"{machine['load_avg_at_start'][0]:.1f} -> {machine['load_avg_at_end'][0]:.1f}")
    w = max(len(r[1]) for r in ROWS)
    for key, label, fmt in ROWS:
        st = summary.get(key)
        if st is None:
            continue
        rng = f"({fmt.format(st['min'])} - {fmt.format(st['max'])})" if st["n"] > 1 else ""
        print(f"  {label:<{w}}  {fmt.format(st['median']):>9} {rng}")
    load = f"load average {machine['load_avg_at_start'][0]:.1f} -> " \
           f"{machine['load_avg_at_end'][0]:.1f}"
    for g in goals:
        med = "-" if g["median"] is None else f"{g['median']:.2f}"
        verdict = g.get("note") or ("met" if g["met"] else "NOT met")
        print(f"  goal: {g['goal']:<50} median {med:>7}  {verdict} ({load})")
    return 0
