"""Lockstep benchmark of the simulator node shell: sim + SAS + command echo, three processes.

``python -m rsra_tools.bench_sim [--rates 500 1000] [--duration 10] [--json]`` starts the
installed ``sas_node`` and ``echo_node``, waits for their "ready", runs ``sim_node`` in
lockstep for ``duration`` simulated seconds at each rate, and reports the lockstep steps per
second and real-time factor parsed from the simulator's "finished" line (wall time from
"running" to the end, startup excluded). Each run uses a fresh isolated DDS domain
(localhost discovery). :func:`bench_lockstep` is the callable for ``rsra bench``.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_FINISHED = re.compile(r"finished: (\d+) steps \(([\d.]+) s simulated in ([\d.]+) s wall")


def _install_root() -> Path:
    try:
        from ament_index_python.packages import get_package_prefix
        return Path(get_package_prefix("rsra_sim")).parent
    except Exception:
        return Path(__file__).resolve().parents[3] / "install"


def _exe(pkg: str, exe: str) -> str:
    return str(_install_root() / pkg / "lib" / pkg / exe)


def _env(domain_id: int) -> dict:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    return env


@contextlib.contextmanager
def _proc(cmd, log: Path, env):
    with open(log, "wb") as f:
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             env=env, start_new_session=True)
    try:
        yield p
    finally:
        for sig, wait in ((signal.SIGINT, 5), (signal.SIGKILL, 5)):
            if p.poll() is not None:
                break
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=wait)


def _wait_text(log: Path, text: str, proc, timeout: float):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if text in log.read_text(errors="replace"):
            return
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    raise RuntimeError(f"{log.name}: no {text!r}:\n{log.read_text(errors='replace')[-2000:]}")


def bench_lockstep(rate_hz: float, duration_s: float = 10.0, domain_id: int | None = None,
                   workdir: str | None = None) -> dict:
    """One lockstep run of sim + SAS + echo; ``{"rate_hz", "steps", "wall_s", "steps_per_s",
    "rtf", "lockstep_timeouts"}``."""
    if domain_id is None:
        domain_id = 1 + (os.getpid() * 7 + int(rate_hz)) % 101
    env = _env(domain_id)
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        d = Path(tmp)
        rate = f"step_rate_hz:={float(rate_hz)}"
        with contextlib.ExitStack() as st:
            sas = st.enter_context(_proc([_exe("rsra_sim", "sas_node"), "--ros-args", "-p", rate],
                                         d / "sas.log", env))
            echo = st.enter_context(_proc([_exe("rsra_tools", "echo_node")], d / "echo.log", env))
            _wait_text(d / "sas.log", "ready", sas, 30)
            _wait_text(d / "echo.log", "ready", echo, 30)
            sim = st.enter_context(_proc(
                [_exe("rsra_sim", "sim_node"), "--ros-args", "-p", rate,
                 "-p", f"duration_s:={float(duration_s)}"], d / "sim.log", env))
            rc = sim.wait(timeout=duration_s * 20 + 60)
            text = (d / "sim.log").read_text(errors="replace")
        m = _FINISHED.search(text)
        if rc != 0 or not m:
            raise RuntimeError(f"simulator exit {rc}:\n{text[-2000:]}")
        steps, sim_s, wall_s = int(m.group(1)), float(m.group(2)), float(m.group(3))
        to = re.search(r"lockstep_timeouts=(\d+)", text)
        return {"rate_hz": float(rate_hz), "steps": steps, "wall_s": wall_s,
                "steps_per_s": steps / wall_s, "rtf": sim_s / wall_s,
                "lockstep_timeouts": int(to.group(1)) if to else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.bench_sim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rates", type=float, nargs="+", default=[500.0, 1000.0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    res = [bench_lockstep(r, a.duration) for r in a.rates]
    if a.json:
        print(json.dumps({f"lockstep_{int(r['rate_hz'])}hz": r for r in res}))
    else:
        print(f"{'rate [Hz]':>10} {'steps':>7} {'wall [s]':>9} {'steps/s':>9} {'RTF':>6} "
              f"{'timeouts':>8}")
        for r in res:
            print(f"{r['rate_hz']:10g} {r['steps']:7d} {r['wall_s']:9.3f} {r['steps_per_s']:9.0f} "
                  f"{r['rtf']:6.2f} {r['lockstep_timeouts']:8d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
