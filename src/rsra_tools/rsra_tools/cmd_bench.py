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
* ``inproc``: the same cores coupled in one process;
* ``control_law``: one supervised controller step, median and p99 [us];
* ``control_law_estimator``: the same with the rotor-state estimator (``estimated_rotor``)
  and azimuth-synchronous filters;
* ``inproc_blade_element`` / ``lockstep_blade_element``: the blade-element plant in process
  and in the lockstep graph;
* ``main_job_s``: wall time of ``rsra run`` (hover, 4 s, recorded and analysed);
* ``sweep``: ``rsra sweep`` cases per minute on the linear plant (hover 4 s, FS-LQR and
  HHC, random rotor speed), on the local process pool and on a Dask LocalCluster
  (2 worker processes) through ``--scheduler``.
"""
from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rsra_common import interfaces as io


def add_arguments(parser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="short runs (smoke test of the bench)")
    parser.add_argument("--realtime-s", type=float, default=30.0, metavar="S",
                        help="duration of the real-time run [s] (default 30)")
    parser.add_argument("--lockstep-s", type=float, default=10.0, metavar="S",
                        help="simulated duration of each lockstep run [s] (default 10)")
    parser.add_argument("--skip-main-job", action="store_true", help="do not time `rsra run`")
    parser.add_argument("--skip-sweep", action="store_true", help="do not time `rsra sweep`")
    parser.add_argument("--skip-blade-element", action="store_true",
                        help="do not time the blade-element plant")
    parser.add_argument("--repeats", type=int, metavar="N",
                        help="repeats of every figure (default 3; --quick: 1)")


def _say(args, text):
    print(text, file=sys.stderr if args.json else sys.stdout, flush=True)


def bench_control_law(n: int = 20000, **settings) -> dict:
    from rsra_common.model import load_model
    from rsra_common.paths import config_path
    from vibration_controller.controller import ControllerSettings, VibrationController
    from vibration_controller.design import design_from_file
    from vibration_controller.gains import Gains
    mf = config_path("rsra_hover_model.yaml")
    model, _ = load_model(mf)
    c = VibrationController(Gains.from_design(design_from_file(mf)), model,
                            ControllerSettings(switch_on_time_s=0.0, **settings), 0.002)
    rng = np.random.default_rng(0)
    acc, rot = rng.normal(size=6) * 1e-2, rng.normal(size=6) * 1e-3
    fus, u_prev = rng.normal(size=8) * 1e-3, np.zeros(4)
    dpsi = model.omega * 0.002
    times = np.empty(n)
    pc = time.perf_counter
    for k in range(n):
        t = k * 0.002
        psi = (k * dpsi) % (2 * np.pi)
        t0 = pc()
        c.step(t, acc, t, rot, t, fus, t, psi, u_prev)
        times[k] = pc() - t0
    return {"median_us": float(np.median(times) * 1e6), "p99_us": float(np.percentile(times, 99) * 1e6)}


def bench_inproc(duration_s: float, scenario: str = "hover") -> dict:
    from .inproc import run_inproc
    from .scenario import load_scenario
    sc = load_scenario(scenario, duration_s=duration_s)
    r = run_inproc(sc, record=False)
    return {"steps": r.steps, "wall_s": r.wall_s, "steps_per_s": r.steps / r.wall_s,
            "rtf": r.steps / sc.step_rate_hz / r.wall_s}


def bench_analysis(workdir: Path, duration_s: float) -> dict:
    """``rsra analyze``'s core on a recorded-format run vs a plain rosbags read of it."""
    from .analysis import analyze
    from .bagio import plain_read, read_run
    from .inproc import run_inproc, write_bag
    from .scenario import load_scenario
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


def bench_sweep(workdir: Path, samples: int = 4, duration_s: float = 4.0) -> dict:
    """Cases/min of ``rsra sweep`` (linear plant) on the local pool and on a Dask cluster.

    The HHC's T is identified before the timed sweeps (cached), so both executors time
    the cases only.
    """
    import yaml
    spec = {"base": "hover", "duration_s": duration_s, "seed": 1, "samples": samples,
            "parameters": {"controller": {"grid": ["fs_lqr", "hhc"]},
                           "omega_scale": {"uniform": [0.97, 1.03]}}}
    path = workdir / "bench-sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    env = dict(os.environ, RSRA_CACHE_DIR=str(workdir / "cache"))
    cmd = [sys.executable, "-m", "rsra_tools.cli", "sweep", str(path), "--no-plots", "--json"]

    def sweep(out, *extra):
        p = subprocess.run(cmd + ["--out", str(workdir / out), *extra], capture_output=True,
                           text=True, env=env, timeout=1800)
        if p.returncode != 0:
            raise RuntimeError(f"sweep failed: {p.stderr[-800:]}")
        return json.loads(p.stdout.strip().splitlines()[-1])
    from .hhc_ident import nominal_t_file
    from .scenario import load_scenario
    old = os.environ.get("RSRA_CACHE_DIR")
    os.environ["RSRA_CACHE_DIR"] = env["RSRA_CACHE_DIR"]
    try:
        nominal_t_file(load_scenario("hover", duration_s=duration_s, controller_type="hhc"))
    finally:
        if old is None:
            os.environ.pop("RSRA_CACHE_DIR")
        else:
            os.environ["RSRA_CACHE_DIR"] = old
    out = {"cases": 2 * samples, "duration_s": duration_s}
    loc = sweep("sweep-local")
    out["local"] = {"workers": loc["workers"], "wall_s": loc["wall_s"],
                    "cases_per_min": loc["cases_per_min"]}
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        dk = sweep("sweep-dask", "--scheduler", cluster.scheduler_address)
    out["dask"] = {"workers": dk["workers"], "wall_s": dk["wall_s"],
                   "cases_per_min": dk["cases_per_min"]}
    return out


def bench_pingpong(env: dict, count: int) -> dict:
    from .orchestrate import NodeProcess, die_with_parent, spawn
    pong = spawn([sys.executable, "-m", "rsra_tools.pingpong", "pong"], env=env,
                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        p = subprocess.run([sys.executable, "-m", "rsra_tools.pingpong", "ping", "--count",
                            str(count)], env=env, capture_output=True, text=True, timeout=300,
                           preexec_fn=die_with_parent)
        if p.returncode != 0:
            raise RuntimeError(f"ping-pong failed: {p.stderr[-500:]}")
        return json.loads(p.stdout.strip().splitlines()[-1])
    finally:
        NodeProcess("pong", "", "", popen=pong).stop(3.0)


_FINISHED = re.compile(r"finished: (\d+) steps \(([\d.]+) s simulated in ([\d.]+) s wall")
_RT = re.compile(r"deadline_misses=(\d+) \(([\d.]+) %\), jitter p50=([\d.]+) us p99=([\d.]+) us "
                 r"max=([\d.]+) us")


def bench_graph(env: dict, rate_hz: float, duration_s: float, clock: str, workdir: Path,
                echo: bool = False, plant: str = "linear") -> dict:
    """Simulator + SAS + controller processes (no recorder); figures from the simulator's log.

    ``echo``: a command echo (zero command per step) replaces the controller, which
    measures the simulator and SAS shells alone (the issue-4 benchmark).
    """
    import yaml
    from .orchestrate import NodeProcess, stop_all
    tag = f"{clock}-{rate_hz:g}{'-echo' if echo else ''}-{plant}"
    out = workdir / tag
    i = 1
    while out.exists():
        i += 1
        out = workdir / f"{tag}-{i}"
    out.mkdir(parents=True)
    over = yaml.safe_dump({"plant": plant}) if plant != "linear" else ""
    params = {
        "rsra_simulator": {"ros__parameters": {
            "step_rate_hz": float(rate_hz), "clock_mode": clock, "duration_s": float(duration_s),
            "lockstep_sources": ["sas", "vibration_controller"],
            "wait_for_subscribers": [f"{io.ROTOR_STATE}:1", f"{io.FUSELAGE_STATE}:1"],
            "overrides_yaml": over}},
        "rsra_sas": {"ros__parameters": {"step_rate_hz": float(rate_hz), "overrides_yaml": over}},
        "vibration_controller": {"ros__parameters": {"step_rate_hz": float(rate_hz),
                                                      "clock_mode": clock}},
    }
    (out / "params.yaml").write_text(yaml.safe_dump(params))
    ros_args = ["--ros-args", "--params-file", str(out / "params.yaml")]
    vib = (NodeProcess("echo", "rsra_tools", "echo_node", ros_args, out) if echo else
           NodeProcess("controller", "vibration_controller", "controller_node", ros_args, out))
    peers = [vib, NodeProcess("sas", "rsra_sim", "sas_node", ros_args, out)]
    sim = NodeProcess("simulator", "rsra_sim", "sim_node", ros_args, out)
    try:
        for n in peers:
            n.start(env)
        for n in peers:
            n.wait_for_log(r"\bready\b", 60)
        sim.start(env)
        sim.popen.wait(timeout=duration_s * 20 + 120)
    finally:
        stop_all([sim] + peers)
    text = sim.log_text()
    m = _FINISHED.search(text)
    if not m:
        raise RuntimeError(f"{clock} {rate_hz:g} Hz run did not finish:\n{sim.tail()}")
    steps, sim_s, wall_s = int(m.group(1)), float(m.group(2)), float(m.group(3))
    res = {"steps": steps, "wall_s": wall_s, "steps_per_s": steps / wall_s, "rtf": sim_s / wall_s}
    if clock == "realtime":
        r = _RT.search(text)
        if r:
            res.update(deadline_misses=int(r.group(1)), missed_deadline_pct=float(r.group(2)),
                       jitter_p50_us=float(r.group(3)), jitter_p99_us=float(r.group(4)),
                       jitter_max_us=float(r.group(5)))
    return res


#: Goals on the medians (issue 15): (figure key, comparison, threshold, text).
GOALS = (("lockstep_rtf_500hz", ">=", 2.0, "lockstep graph >= 2x real time at 500 Hz"),
         ("steps_per_pingpong_500hz", ">=", 0.6, ">= 0.6 steps per ping-pong round trip"),
         ("inproc_rtf", ">=", 50.0, "in process >= 50x real time at 500 Hz"))


def _one_repeat(args, env, tmp: Path, quick: bool, lock_s: float, rt_s: float) -> dict:
    """Every figure once; the baseline right before the graph runs, ratios within."""
    r = {}
    _say(args, "  control-law step ...")
    cl = bench_control_law(2000 if quick else 20000)
    r["control_law_median_us"], r["control_law_p99_us"] = cl["median_us"], cl["p99_us"]
    ce = bench_control_law(2000 if quick else 20000, mode="estimated_rotor",
                           filter_domain="azimuth")
    r["control_law_estimator_median_us"] = ce["median_us"]
    _say(args, "  in-process run ...")
    ip = bench_inproc(2.0 if quick else 20.0)
    r["inproc_steps_per_s"], r["inproc_rtf"] = ip["steps_per_s"], ip["rtf"]
    if not args.skip_blade_element:
        _say(args, "  in-process run, blade-element plant ...")
        r["inproc_blade_element_rtf"] = bench_inproc(2.0 if quick else 10.0,
                                                     "hover_blade_element")["rtf"]
    _say(args, "  rclpy ping-pong ...")
    pp = bench_pingpong(env, 500 if quick else 5000)
    r["pingpong_round_trips_per_s"], r["pingpong_rtt_p50_us"] = (pp["round_trips_per_s"],
                                                                 pp["rtt_p50_us"])
    for rate in (500.0, 1000.0):
        tag = "500hz" if rate == 500.0 else "1khz"
        _say(args, f"  lockstep sim + SAS + command echo at {rate:g} Hz ...")
        echo = bench_graph(env, rate, lock_s, "lockstep", tmp, echo=True)
        _say(args, f"  lockstep graph at {rate:g} Hz ...")
        g = bench_graph(env, rate, lock_s, "lockstep", tmp)
        r[f"lockstep_echo_rtf_{tag}"] = echo["rtf"]
        r[f"lockstep_rtf_{tag}"] = g["rtf"]
        r[f"lockstep_steps_per_s_{tag}"] = g["steps_per_s"]
        r[f"steps_per_pingpong_{tag}"] = g["steps_per_s"] / pp["round_trips_per_s"]
        r[f"controller_node_overhead_us_{tag}"] = 1e6 * (1.0 / g["steps_per_s"]
                                                         - 1.0 / echo["steps_per_s"])
    if not args.skip_blade_element:
        _say(args, "  lockstep graph at 500 Hz, blade-element plant ...")
        r["lockstep_blade_element_rtf_500hz"] = bench_graph(env, 500.0, lock_s, "lockstep", tmp,
                                                            plant="blade_element")["rtf"]
    _say(args, f"  analysis of a {6 if quick else 60} s run vs a plain rosbags read ...")
    an_dir = tmp / f"an-{len(list(tmp.glob('an-*')))}"
    an_dir.mkdir()
    an = bench_analysis(an_dir, 6.0 if quick else 60.0)
    r["analysis_s"], r["plain_read_s"] = an["analyze_s"], an["plain_read_s"]
    r["analysis_vs_plain_read"] = an["ratio"]
    _say(args, f"  real-time graph at 500 Hz for {rt_s:g} s ...")
    rt = bench_graph(env, 500.0, rt_s, "realtime", tmp)
    for k in ("jitter_p50_us", "jitter_p99_us", "jitter_max_us", "missed_deadline_pct"):
        r[f"realtime_{k}"] = rt.get(k)
    if not args.skip_main_job:
        _say(args, "  main job (rsra run, hover 4 s) ...")
        from .orchestrate import die_with_parent
        out = tmp / f"main-{len(list(tmp.glob('main-*')))}"
        t0 = time.monotonic()
        p = subprocess.run([sys.executable, "-m", "rsra_tools.cli", "run", "--out", str(out),
                            "--json"], capture_output=True, text=True, preexec_fn=die_with_parent)
        r["main_job_s"] = time.monotonic() - t0 if p.returncode == 0 else None
    if not args.skip_sweep:
        _say(args, "  sweep cases/min (linear plant; local pool and a Dask cluster) ...")
        sw_dir = tmp / f"sw-{len(list(tmp.glob('sw-*')))}"
        sw_dir.mkdir()
        sw = bench_sweep(sw_dir, 2 if quick else 4, 2.0 if quick else 4.0)
        r["sweep_cases_per_min_local"] = sw["local"]["cases_per_min"]
        r["sweep_cases_per_min_dask"] = sw["dask"]["cases_per_min"]
    return r


def summarize(repeats: list[dict]) -> dict:
    """Per figure: median, min, max over the repeats (None values skipped)."""
    out = {}
    for key in repeats[0]:
        vals = [r[key] for r in repeats if r.get(key) is not None]
        if vals:
            out[key] = {"median": float(np.median(vals)), "min": float(min(vals)),
                        "max": float(max(vals)), "n": len(vals)}
    return out


def _goal_status(summary: dict) -> list[dict]:
    res = []
    for key, op, thr, text in GOALS:
        med = summary.get(key, {}).get("median")
        ok = med is not None and (med >= thr if op == ">=" else med <= thr)
        res.append({"goal": text, "figure": key, "median": med, "met": bool(ok)})
    return res


ROWS = (  # (figure key, label, format)
    ("control_law_median_us", "control-law step median [us]", "{:.1f}"),
    ("control_law_p99_us", "control-law step p99 [us]", "{:.1f}"),
    ("control_law_estimator_median_us", "control-law step, estimator + azimuth filters [us]",
     "{:.1f}"),
    ("inproc_rtf", "in process, 500 Hz hover [x real time]", "{:.1f}"),
    ("inproc_blade_element_rtf", "in process, blade-element plant [x real time]", "{:.1f}"),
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
    ("sweep_cases_per_min_local", "sweep, local process pool [cases/min]", "{:.1f}"),
    ("sweep_cases_per_min_dask", "sweep, Dask LocalCluster (2 workers) [cases/min]", "{:.1f}"),
)


def run(args) -> int:
    from .orchestrate import isolated_env, pick_domain_id, stop_signals
    quick = args.quick
    n_rep = args.repeats if args.repeats is not None else (1 if quick else 3)
    if n_rep < 1:
        print("rsra bench: --repeats must be >= 1", file=sys.stderr)
        return 2
    lock_s = 2.0 if quick else args.lockstep_s
    rt_s = 3.0 if quick else args.realtime_s
    env = isolated_env(pick_domain_id())
    machine = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
               "python": platform.python_version(), "rmw": env.get("RMW_IMPLEMENTATION"),
               "load_avg_at_start": list(os.getloadavg())}
    repeats = []
    try:
        with stop_signals() as fired, tempfile.TemporaryDirectory(prefix="rsra-bench-") as tmp:
            for i in range(n_rep):
                _say(args, f"repeat {i + 1} of {n_rep}:")
                repeats.append(_one_repeat(args, env, Path(tmp), quick, lock_s, rt_s))
    except KeyboardInterrupt:
        sig = fired[0] if fired else 2
        print(f"rsra bench: stopped by signal {sig}; its nodes are stopped", file=sys.stderr)
        return 128 + sig
    machine["load_avg_at_end"] = list(os.getloadavg())
    summary = summarize(repeats)
    goals = _goal_status(summary)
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
    for g in goals:
        med = "-" if g["median"] is None else f"{g['median']:.2f}"
        print(f"  goal: {g['goal']:<45} median {med:>7}  {'met' if g['met'] else 'NOT met'}")
    return 0
