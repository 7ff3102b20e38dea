"""A real-time run with one node stalled on purpose, and the truth N/rev envelope around it.

    python tests/helpers/stall_run.py --target simulator --stall-ms 30 --at 9.3 --out DIR
    python tests/helpers/stall_run.py --envelope DIR/bag --at 9.3     # the envelope only

Starts ``rsra run --clock realtime --duration D --out DIR`` (one host), waits for the
simulator's "running" line, and ``at`` seconds of run time later freezes the target node's
process (SIGSTOP) for ``stall_ms``, then resumes it (SIGCONT): a stall of known length at a
known time instead of waiting for a random one. The node is found among the run's own
children by its executable (never by a broad name). Afterwards it prints the run's
whole-run windows (from ``rsra run``'s own analysis), the stall's measured length, and the
truth N/rev envelope around it: per half revolution the N/rev amplitude of w_dot, p_dot,
q_dot over one revolution, in dB below the "before" level, its worst and how long it spends
more than 6 dB above its steady level (the 2 s before the stall).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

EXES = {"simulator": "sim_node", "controller": "controller_node", "sas": "sas_node"}
AXES3 = ("w_dot", "p_dot", "q_dot")


def _children(pid: int) -> list[tuple[int, str]]:
    """The descendants of ``pid``: (pid, command line)."""
    out = subprocess.run(["ps", "-ww", "-e", "-o", "pid=,ppid=,args="], capture_output=True,
                         text=True).stdout
    kids: dict = {}
    for line in out.splitlines():
        p, pp, args = line.split(None, 2) if len(line.split(None, 2)) == 3 else (*line.split(), "")
        kids.setdefault(int(pp), []).append((int(p), args))
    rows, todo = [], [pid]
    while todo:
        for row in kids.get(todo.pop(), []):
            rows.append(row)
            todo.append(row[0])
    return rows


def run_with_stall(target: str, stall_s: float, at_s: float, duration: float, out: Path,
                   extra=()) -> dict:
    """Run, stall ``target`` at run time ``at_s`` for ``stall_s``; returns what happened."""
    log = open(out.with_suffix(".log"), "w")
    cmd = ["rsra", "run", "--clock", "realtime", "--duration", f"{duration:g}", "--out",
           str(out), *extra]
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
    info: dict = {"target": target, "stall_ms": 1e3 * stall_s, "at_s": at_s}
    try:
        sim_log = out / "logs" / "simulator.log"
        t_run = None
        t_limit = time.monotonic() + 90
        while t_run is None and time.monotonic() < t_limit and proc.poll() is None:
            if sim_log.exists() and "running" in sim_log.read_text(errors="replace"):
                t_run = time.monotonic()
                break
            time.sleep(0.005)
        if t_run is None:
            raise RuntimeError("the simulator never printed 'running'")
        pid = None
        if stall_s > 0:
            exe = EXES[target]
            for p, args in _children(proc.pid):
                if exe in args.split(" ")[0] or f"/{exe}" in args:
                    pid = p
            if pid is None:
                raise RuntimeError(f"no {exe} among the run's children: {_children(proc.pid)}")
        while time.monotonic() < t_run + at_s:
            time.sleep(0.001)
        if pid is not None:
            t0 = time.perf_counter()
            os.kill(pid, signal.SIGSTOP)
            time.sleep(stall_s)
            os.kill(pid, signal.SIGCONT)
            info["measured_stall_ms"] = 1e3 * (time.perf_counter() - t0)
            info["wall_at_s"] = time.monotonic() - t_run
        proc.wait(timeout=duration + 120)
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=30)
        log.close()
    info["returncode"] = proc.returncode
    return info


def envelope(bag: str | Path, at_s: float, settle_s: float = 2.0) -> dict:
    """The truth N/rev envelope around run time ``at_s`` (see module docstring)."""
    from rsra_tools.analysis.channels import rotor_reference, truth_series
    from rsra_tools.analysis.harmonics import sliding_harmonic
    from rsra_tools.bag.read import read_run
    run = read_run(bag)
    warn: list = []
    omega, nb, psi0 = rotor_reference(run, warn)
    s = truth_series(run, warn)
    w = nb * omega
    rev = 2 * np.pi / omega
    step = max(1, int(round(0.5 * rev / s.sample_period_s)))
    out: dict = {}
    for ax in AXES3:
        tc, coef = sliding_harmonic(s.t, s.y[ax], w, rev, step=step, harmonics=(1, 2),
                                    phase0=nb * psi0)
        amp = np.abs(coef)
        before = np.median(amp[tc < 0.9])          # before switch-on (1 s)
        db = 20 * np.log10(before / np.maximum(amp, 1e-30))
        steady = (tc > at_s - settle_s) & (tc < at_s - 0.5)
        ref = float(np.median(db[steady]))
        near = (tc > at_s - 0.5) & (tc < at_s + 3.0)
        worst = float(db[near].min())
        up = near & (db < ref - 6.0)
        span = float(up.sum() * step * s.sample_period_s)    # time spent > 6 dB up
        out[ax] = {"steady_db": round(ref, 1), "worst_db": round(worst, 1),
                   "t_worst": round(float(tc[near][np.argmin(db[near])]), 3),
                   "over_6db_s": round(span, 3)}
    return out


def windows_text(log_path: Path) -> str:
    lines = log_path.read_text(errors="replace").splitlines()
    keep, on = [], False
    for ln in lines:
        if ln.startswith("Whole run:"):
            on = True
        if on:
            keep.append(ln)
            if ln.startswith("messages:"):
                break
        if ln.startswith("simulator finished"):
            keep.insert(0, ln)
    return "\n".join(keep)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", choices=sorted(EXES), default="simulator")
    ap.add_argument("--stall-ms", type=float, default=30.0)
    ap.add_argument("--at", type=float, default=9.3, help="run time of the stall [s]")
    ap.add_argument("--duration", type=float, default=17.0)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--envelope", metavar="BAG")
    ap.add_argument("--extra", nargs=argparse.REMAINDER, default=[],
                    help="more rsra run arguments")
    a = ap.parse_args(argv)
    if a.envelope:
        print(json.dumps(envelope(a.envelope, a.at)))
        return 0
    if a.out is None:
        ap.error("--out is required")
    info = run_with_stall(a.target, a.stall_ms * 1e-3, a.at, a.duration, a.out, a.extra)
    print(windows_text(a.out.with_suffix(".log")))
    info["envelope"] = envelope(a.out / "bag", info.get("wall_at_s", a.at))
    print(json.dumps(info))
    return 0


if __name__ == "__main__":
    sys.exit(main())
