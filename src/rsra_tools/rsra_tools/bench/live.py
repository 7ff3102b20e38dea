"""Benchmark (``rsra bench``, row "live"): the lockstep real-time factor of ``rsra run`` with and without ``--live``.

Three runs per repeat, back to back: without ``--live``; with ``--live`` and a Foxglove
client subscribed to every channel and reading, the client at SCHED_IDLE (it gets a CPU only
when the run does not want one, as a viewer on another machine would: what ``--live`` itself
costs the run); and the same with the client at niceness 10 (a viewer sharing the rig's
cores: its own CPU is then the run's loss too). Each gives the simulator's own real-time
factor (its "finished" log line: simulated time over the wall time of the stepping loop),
and the ratios to the run without; and the CPU seconds of ``rsra run`` with all its node
processes (their rusage, which a loaded machine inflates far less than the wall clock), the
client's not included. The goals: the median ratio with the idle client >= 0.95
(``--live`` within 5 %), judged on at least 9 repeats, and at most 10 % extra CPU (stable
enough to judge on fewer); the nice-10 figure is printed beside them.
"""
from __future__ import annotations

import json
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["bench_live_pair", "GOAL", "CPU_GOAL", "ROWS"]

_RTF = re.compile(r"real-time factor ([0-9.]+)")
#: (figure key, comparison, threshold, text)
GOAL = ("live_rtf_ratio_500hz", ">=", 0.95, "lockstep with --live within 5 % of without")
CPU_GOAL = ("live_cpu_overhead_pct", "<=", 10.0, "--live adds <= 10 % CPU")
ROWS = (("lockstep_run_rtf_500hz", "rsra run lockstep 500 Hz [x real time]", "{:.2f}"),
        ("lockstep_run_live_rtf_500hz",
         "rsra run --live lockstep 500 Hz, client reading at SCHED_IDLE [x real time]", "{:.2f}"),
        ("live_rtf_ratio_500hz", "--live / without (same repeat)", "{:.3f}"),
        ("live_rtf_ratio_shared_500hz",
         "--live / without, the client at nice 10 on the run's cores", "{:.3f}"),
        ("run_cpu_s", "rsra run lockstep: CPU of all its processes [s]", "{:.1f}"),
        ("live_cpu_overhead_pct", "--live: extra CPU of the run (its server process, start-up included) [%]",
         "{:.1f}"))


def client_main(port: int, timeout_s: float = 600.0) -> int:
    """A Foxglove WebSocket client that subscribes to every channel and reads all of it
    until the server goes away; prints the count of data messages."""
    from websockets.sync.client import connect
    n = 0
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        try:
            with connect(f"ws://127.0.0.1:{port}",
                         subprotocols=["foxglove.sdk.v1"],  # type: ignore[list-item]
                         max_size=None, open_timeout=2) as ws:
                for raw in ws:
                    if isinstance(raw, str):
                        m = json.loads(raw)
                        if m.get("op") == "advertise":
                            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                                {"id": c["id"], "channelId": c["id"]} for c in m["channels"]]}))
                    else:
                        n += 1
            break
        except OSError:
            time.sleep(0.1)
        except Exception:
            break
    print(n, flush=True)
    return 0


def _client_sched(policy: str):
    from rsra_tools.runs.orchestrate import die_with_parent

    def pre():
        die_with_parent()
        os.nice(10)
        if policy == "idle":
            os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
    return pre


def _one(workdir: Path, duration_s: float, env: dict, live: bool,
         policy: str = "idle") -> tuple[float, int, float]:
    """``(simulator RTF, client messages, CPU seconds of rsra run and all its nodes)``."""
    from rsra_tools.runs.orchestrate import die_with_parent
    out = workdir / f"{'live' if live else 'plain'}-{len(list(workdir.glob('*')))}"
    cmd = [sys.executable, "-m", "rsra_tools.cli", "run", "--duration", str(duration_s),
           "--clock", "lockstep", "--no-analyze", "--out", str(out)]
    client: subprocess.Popen[str] | None = None
    if live:            # the viewer: its own process, niced like the live node
        from rsra_tools.live.server import free_port_pair
        port = free_port_pair()
        cmd += ["--live", "--live-port", str(port)]
        client = subprocess.Popen([sys.executable, "-m", __name__, "client", str(port)],
                                  stdout=subprocess.PIPE, text=True,
                                  preexec_fn=_client_sched(policy))
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, preexec_fn=die_with_parent)
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (ru1.ru_utime - ru0.ru_utime) + (ru1.ru_stime - ru0.ru_stime)
    n = 0
    if client is not None:
        try:
            n = int((client.communicate(timeout=30)[0] or "0").split()[-1])
        except (subprocess.TimeoutExpired, ValueError, IndexError):
            client.kill()
            client.wait()
    m = _RTF.search(p.stdout)
    if p.returncode != 0 or not m:
        raise RuntimeError(f"rsra run{' --live' if live else ''} failed ({p.returncode}):\n"
                           f"{p.stderr[-2000:]}")
    return float(m.group(1)), n, cpu


def bench_live_pair(workdir: Path, duration_s: float, env: dict) -> dict:
    """One repeat: ``rsra run`` lockstep without ``--live``, with it, with it at a nice-10 client.

    With ``--live`` a Foxglove client reads every channel, first at SCHED_IDLE, then at nice 10.

    Parameters
    ----------
    workdir : pathlib.Path
        Directory for the three runs (created if missing).
    duration_s : float
        Simulated duration of each run [s].
    env : dict
        Environment of the ``rsra run`` processes.

    Returns
    -------
    dict
        The simulator's real-time factors ``lockstep_run_rtf_500hz`` and
        ``lockstep_run_live_rtf_500hz``, the ratios ``live_rtf_ratio_500hz`` and
        ``live_rtf_ratio_shared_500hz`` (nice-10 client), ``live_client_messages``,
        ``run_cpu_s`` and ``run_live_cpu_s`` (the run and its nodes, client excluded) [s] and
        ``live_cpu_overhead_pct``.

    Raises
    ------
    RuntimeError
        If a run exits non-zero or prints no real-time factor.
    """
    workdir.mkdir(parents=True, exist_ok=True)
    plain, _, cpu0 = _one(workdir, duration_s, env, live=False)
    live, n, cpu1 = _one(workdir, duration_s, env, live=True, policy="idle")
    shared, _, _ = _one(workdir, duration_s, env, live=True, policy="nice")
    return {"lockstep_run_rtf_500hz": plain, "lockstep_run_live_rtf_500hz": live,
            "live_rtf_ratio_500hz": live / plain, "live_client_messages": n,
            "live_rtf_ratio_shared_500hz": shared / plain,
            "run_cpu_s": cpu0, "run_live_cpu_s": cpu1, "live_cpu_overhead_pct": 100 * (cpu1 / cpu0 - 1)}


if __name__ == "__main__" and len(sys.argv) == 3 and sys.argv[1] == "client":
    sys.exit(client_main(int(sys.argv[2])))
