"""One repeat of every benchmark, the medians over repeats, the goals and the printed rows."""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from rsra_tools.console import say

from .analysis import bench_analysis
from .control_law import bench_control_law
from .graph import bench_graph, bench_pingpong
from .hil import ROWS as HIL_ROWS
from .inproc import bench_inproc
from .live import CPU_GOAL as LIVE_CPU_GOAL, GOAL as LIVE_GOAL, ROWS as LIVE_ROWS
from .live import bench_live_pair
from .run_inproc import bench_run_inproc
from .sweep import bench_sweep

#: Goals on the medians: (figure key, comparison, threshold, text).
GOALS = (("run_inproc_rtf", ">=", 100.0, "rsra run --inproc with its bag >= 100x real time"),
         ("run_inproc_bag_pct", "<=", 20.0, "the bag <= 20 % of rsra run --inproc's time"),
         ("inproc_rtf", ">=", 200.0, "in process (no bag) >= 200x real time at 500 Hz"),
         ("inproc_blade_element_rtf", ">=", 30.0, "blade-element plant in process >= 30x"),
         ("lockstep_blade_element_rtf_500hz", ">=", 3.0,
          "lockstep graph, blade-element plant >= 3x"),
         ("steps_per_pingpong_500hz", ">=", 0.8, ">= 0.8 steps per ping-pong round trip"),
         ("lockstep_rtf_1khz", ">=", 2.0, "lockstep graph >= 2x real time at 1 kHz"),
         LIVE_GOAL, LIVE_CPU_GOAL)
#: Goals on a noisy ratio: judged only on the median of at least this many repeats.
MIN_REPEATS = {LIVE_GOAL[0]: 9}


def _control_law_rows(r: dict, quick: bool) -> None:
    cl = bench_control_law(2000 if quick else 20000)
    r["control_law_median_us"], r["control_law_p99_us"] = cl["median_us"], cl["p99_us"]
    ce = bench_control_law(2000 if quick else 20000, mode="estimated_rotor",
                           filter_domain="azimuth")
    r["control_law_estimator_median_us"] = ce["median_us"]


def _inproc_rows(r: dict, args, tmp: Path, quick: bool) -> None:
    """``rsra run --inproc`` end to end; the in-process loop (compiled, and the Python loop
    as the reference); the blade-element plant in process."""
    long_s, short_s = (40.0, 4.0) if quick else (120.0, 4.0)
    say(args.json, f"  rsra run --inproc with its bag, {long_s:g} s minus {short_s:g} s ...")
    r.update(bench_run_inproc(tmp / "run-inproc", long_s, short_s))
    say(args.json, "  in-process run (compiled loop, then the Python loop) ...")
    ip = bench_inproc(2.0 if quick else 20.0)
    r["inproc_steps_per_s"], r["inproc_rtf"], r["inproc_cpu_rtf"] = (
        ip["steps_per_s"], ip["rtf"], ip["cpu_rtf"])
    r["inproc_loop"] = ip["loop"]
    py = bench_inproc(2.0 if quick else 6.0, loop="python")
    r["inproc_python_rtf"], r["inproc_python_cpu_rtf"] = py["rtf"], py["cpu_rtf"]
    if not args.skip_blade_element:
        say(args.json, "  in-process run, blade-element plant ...")
        # the default plant's own gains: the paper's gains are unstable on it (issue 27)
        be = bench_inproc(2.0 if quick else 10.0, "hover_blade_element_linearised_gains")
        r["inproc_blade_element_rtf"] = be["rtf"]
        r["inproc_blade_element_cpu_rtf"] = be["cpu_rtf"]


def _graph_rows(r: dict, args, env, tmp: Path, quick: bool, lock_s: float) -> None:
    """The rclpy ping-pong and the lockstep graph at 500 Hz and 1 kHz (and with the
    blade-element plant)."""
    say(args.json, "  rclpy ping-pong ...")
    pp = bench_pingpong(env, 500 if quick else 5000)
    r["pingpong_round_trips_per_s"], r["pingpong_rtt_p50_us"] = (pp["round_trips_per_s"],
                                                                 pp["rtt_p50_us"])
    for rate in (500.0, 1000.0):
        tag = "500hz" if rate == 500.0 else "1khz"
        say(args.json, f"  lockstep sim + SAS + command echo at {rate:g} Hz ...")
        echo = bench_graph(env, rate, lock_s, "lockstep", tmp, echo=True)
        say(args.json, f"  lockstep graph at {rate:g} Hz ...")
        g = bench_graph(env, rate, lock_s, "lockstep", tmp)
        r[f"lockstep_echo_rtf_{tag}"] = echo["rtf"]
        r[f"lockstep_rtf_{tag}"] = g["rtf"]
        r[f"lockstep_steps_per_s_{tag}"] = g["steps_per_s"]
        r[f"steps_per_pingpong_{tag}"] = g["steps_per_s"] / pp["round_trips_per_s"]
        r[f"controller_node_overhead_us_{tag}"] = 1e6 * (1.0 / g["steps_per_s"]
                                                         - 1.0 / echo["steps_per_s"])
    if not args.skip_blade_element:
        say(args.json, "  lockstep graph at 500 Hz, blade-element plant ...")
        r["lockstep_blade_element_rtf_500hz"] = bench_graph(env, 500.0, lock_s, "lockstep", tmp,
                                                            plant="blade_element")["rtf"]


def _analysis_and_realtime_rows(r: dict, args, env, tmp: Path, quick: bool,
                                rt_s: float) -> None:
    say(args.json, f"  analysis of a {6 if quick else 60} s run vs a plain rosbags read ...")
    an_dir = tmp / f"an-{len(list(tmp.glob('an-*')))}"
    an_dir.mkdir()
    an = bench_analysis(an_dir, 6.0 if quick else 60.0)
    r["analysis_s"], r["plain_read_s"] = an["analyze_s"], an["plain_read_s"]
    r["analysis_vs_plain_read"] = an["ratio"]
    say(args.json, f"  real-time graph at 500 Hz for {rt_s:g} s ...")
    rt = bench_graph(env, 500.0, rt_s, "realtime", tmp)
    for k in ("jitter_p50_us", "jitter_p99_us", "jitter_max_us", "missed_deadline_pct"):
        r[f"realtime_{k}"] = rt.get(k)


def _main_job_row(r: dict, args, tmp: Path) -> None:
    say(args.json, "  main job (rsra run, hover 4 s) ...")
    from rsra_tools.runs.orchestrate import die_with_parent
    out = tmp / f"main-{len(list(tmp.glob('main-*')))}"
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "rsra_tools.cli", "run", "--out", str(out),
                        "--json"], capture_output=True, text=True, preexec_fn=die_with_parent)
    r["main_job_s"] = time.monotonic() - t0 if p.returncode == 0 else None


def _sweep_and_hil_rows(r: dict, args, tmp: Path, quick: bool, lock_s: float,
                        rt_s: float) -> None:
    if not args.skip_sweep:
        say(args.json, "  sweep cases/min (linear plant; local pool and a Dask cluster) ...")
        sw_dir = tmp / f"sw-{len(list(tmp.glob('sw-*')))}"
        sw_dir.mkdir()
        sw = bench_sweep(sw_dir, 2 if quick else 4, 2.0 if quick else 4.0)
        r["sweep_cases_per_min_local"] = sw["local"]["cases_per_min"]
        r["sweep_cases_per_min_dask"] = sw["dask"]["cases_per_min"]
    if not getattr(args, "skip_hil", False):
        from rsra_tools.runs.netns import unavailable_reason
        from .hil import bench_hil
        reason = unavailable_reason()
        if reason:
            say(args.json, f"  one host vs two hosts: skipped ({reason})")
        else:
            say(args.json, "  one host (shared memory) vs two hosts (--hil netns, UDP) ...")
            r.update(bench_hil(tmp, lock_s, min(rt_s, 10.0)))


def _live_rows(r: dict, args, env, tmp: Path, lock_s: float) -> None:
    say(args.json, f"  rsra run lockstep {lock_s:g} s without and with --live ...")
    r.update(bench_live_pair(tmp / f"live-{len(list(tmp.glob('live-*')))}", lock_s, env))


def one_repeat(args, env, tmp: Path, quick: bool, lock_s: float, rt_s: float) -> dict:
    """Every figure once; the baseline right before the graph runs, ratios within.

    Parameters
    ----------
    args : argparse.Namespace
        ``rsra bench``'s arguments (``json``, ``live_only``, ``skip_*``).
    env : dict
        The environment of the node processes (their DDS domain).
    tmp : Path
        Scratch directory of the repeats.
    quick : bool
        Shorter runs (``--quick``).
    lock_s, rt_s : float
        Simulated seconds of the lockstep and real-time graph runs.

    Returns
    -------
    dict
        Figure key -> value (None where a figure could not be taken).
    """
    r: dict[str, Any] = {"load_avg_1min": os.getloadavg()[0]}
    if getattr(args, "live_only", False):
        _live_rows(r, args, env, tmp, lock_s)
        return r
    say(args.json, "  control-law step ...")
    _control_law_rows(r, quick)
    _inproc_rows(r, args, tmp, quick)
    _graph_rows(r, args, env, tmp, quick, lock_s)
    _analysis_and_realtime_rows(r, args, env, tmp, quick, rt_s)
    if not args.skip_main_job:
        _main_job_row(r, args, tmp)
    if not getattr(args, "skip_live", False):
        _live_rows(r, args, env, tmp, lock_s)
    _sweep_and_hil_rows(r, args, tmp, quick, lock_s, rt_s)
    return r


def summarize(repeats: list[dict]) -> dict:
    """Per figure: median, min and max over the repeats.

    Parameters
    ----------
    repeats : list of dict
        :func:`one_repeat` outputs (at least one); the first gives the figure keys.

    Returns
    -------
    dict
        ``{figure: {median, min, max, n}}`` over the numeric values; None and non-numbers (e.g.
        which loop ran) are skipped (the repeats keep them), a figure with none left out.
    """
    out = {}
    for key in repeats[0]:
        vals = [r[key] for r in repeats
                if isinstance(r.get(key), (int, float)) and not isinstance(r.get(key), bool)]
        if vals:
            out[key] = {"median": float(np.median(vals)), "min": float(min(vals)),
                        "max": float(max(vals)), "n": len(vals)}
    return out


def goal_status(summary: dict, args=None) -> list[dict]:
    """Each goal of :data:`GOALS` judged on its figure's median.

    Parameters
    ----------
    summary : dict
        :func:`summarize` output.
    args : argparse.Namespace, optional
        Unused.

    Returns
    -------
    list of dict
        ``goal`` (text), ``figure``, ``median``, ``met`` (bool; None with a ``note`` for a noisy
        ratio of :data:`MIN_REPEATS` on fewer repeats); a figure not measured is left out.
    """
    res = []
    for key, op, thr, text in GOALS:
        st = summary.get(key)
        if st is None:
            continue                    # not measured (--skip-*, --live-only, --quick)
        med = st["median"]
        need = MIN_REPEATS.get(key, 1)
        if st["n"] < need:
            res.append({"goal": text, "figure": key, "median": med, "met": None,
                        "note": f"not judged: {st['n']} repeat(s), needs the median of "
                                f">= {need}"})
            continue
        ok = med >= thr if op == ">=" else med <= thr
        res.append({"goal": text, "figure": key, "median": med, "met": bool(ok)})
    return res


ROWS = (  # (figure key, label, format)
    ("load_avg_1min", "load average (1 min) at the repeat's start", "{:.1f}"),
    ("run_inproc_rtf", "rsra run --inproc with its bag, 120 s - 4 s (--quick 40 - 4) "
     "[x real time]", "{:.1f}"),
    ("run_inproc_cpu_rtf", "the same on CPU time [x real time]", "{:.1f}"),
    ("run_inproc_bag_pct", "its bag: write_bag's added CPU / (run + bag)'s [%]", "{:.1f}"),
    ("control_law_median_us", "control-law step median [us]", "{:.1f}"),
    ("control_law_p99_us", "control-law step p99 [us]", "{:.1f}"),
    ("control_law_estimator_median_us", "control-law step, estimator + azimuth filters [us]",
     "{:.1f}"),
    ("inproc_rtf", "in process, 500 Hz hover, no bag, compiled loop [x real time]", "{:.1f}"),
    ("inproc_cpu_rtf", "the same on CPU time [x real time]", "{:.1f}"),
    ("inproc_python_rtf", "in process, the Python loop (reference) [x real time]", "{:.1f}"),
    ("inproc_python_cpu_rtf", "the same on CPU time [x real time]", "{:.1f}"),
    ("inproc_blade_element_rtf", "in process, blade-element plant, compiled loop "
     "[x real time]", "{:.1f}"),
    ("inproc_blade_element_cpu_rtf", "the same on CPU time [x real time]", "{:.1f}"),
    ("pingpong_round_trips_per_s", "rclpy ping-pong [round trips/s]", "{:.0f}"),
    ("lockstep_rtf_500hz", "lockstep graph 500 Hz [x real time]", "{:.2f}"),
    ("steps_per_pingpong_500hz", "lockstep 500 Hz [steps per ping-pong]", "{:.2f}"),
    ("lockstep_rtf_1khz", "lockstep graph 1 kHz [x real time]", "{:.2f}"),
    ("lockstep_blade_element_rtf_500hz", "lockstep graph, blade-element plant [x real time]",
     "{:.2f}"),
    ("lockstep_echo_rtf_500hz", "sim + SAS + echo 500 Hz [x real time]", "{:.2f}"),
    ("lockstep_echo_rtf_1khz", "sim + SAS + echo 1 kHz [x real time]", "{:.2f}"),
    ("controller_node_overhead_us_500hz", "controller node cost over echo [us/step]", "{:.0f}"),
    ("realtime_jitter_p50_us", "real time 500 Hz jitter p50 [us]", "{:.1f}"),
    ("realtime_jitter_p99_us", "real time 500 Hz jitter p99 [us]", "{:.0f}"),
    ("realtime_jitter_max_us", "real time 500 Hz jitter max [us]", "{:.0f}"),
    ("realtime_missed_deadline_pct", "real time 500 Hz missed deadlines [%]", "{:.3f}"),
    ("analysis_s", "analysis of the bench bag (60 s; --quick 6 s) [s]", "{:.2f}"),
    ("analysis_vs_plain_read", "analysis / plain rosbags read", "{:.2f}"),
    ("main_job_s", "main job (rsra run hover 4 s) [s]", "{:.1f}"),
    *LIVE_ROWS,
    ("sweep_cases_per_min_local", "sweep, local process pool [cases/min]", "{:.1f}"),
    ("sweep_cases_per_min_dask", "sweep, Dask LocalCluster (2 workers) [cases/min]", "{:.1f}"),
) + HIL_ROWS
