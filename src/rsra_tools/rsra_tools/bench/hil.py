"""One host (shared memory) against two hosts (``--hil netns``, UDP over a veth pair).

Four ``rsra run`` graphs of the hover scenario (recorder included, no analysis): lockstep
and real time, each on one host and on two. Figures:

* ``hil_latency_{p50,p99}_us_{shm,udp}`` -- sensor-publish to command-receipt latency of
  the middleware: a FuselageAccel published on the rig, echoed by the flight computer,
  received back on the rig (the rclpy ping-pong of :mod:`.graph`, 2000 round trips after
  200 warm-up; one host over shared memory, two hosts over the veth). The controller's own
  step (``control_law_median_us``) adds to it in the graph. (The bag cannot give it: its log
  time is the header stamp, simulation time.);
* ``hil_lockstep_rtf_{shm,udp}`` -- lockstep real-time factor (simulated / wall);
* ``hil_missed_deadline_pct_{shm,udp}`` -- real-time missed deadlines [%] of the ticks;
* ``hil_bytes_per_step_udp`` -- bytes crossing the veth per step, both ways (run.json).
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

__all__ = ["bench_hil", "pingpong", "ROWS"]

_FINISHED = re.compile(r"finished: (\d+) steps \(([\d.]+) s simulated in ([\d.]+) s wall")
_MISSES = re.compile(r"deadline_misses=(\d+) \(([\d.]+) %\)")

ROWS = (
    ("hil_latency_p50_us_shm", "sensor -> reply p50, one host, shared memory [us]", "{:.0f}"),
    ("hil_latency_p50_us_udp", "sensor -> reply p50, two hosts, UDP veth [us]", "{:.0f}"),
    ("hil_latency_p99_us_shm", "sensor -> reply p99, one host, shared memory [us]", "{:.0f}"),
    ("hil_latency_p99_us_udp", "sensor -> reply p99, two hosts, UDP veth [us]", "{:.0f}"),
    ("hil_lockstep_rtf_shm", "lockstep 500 Hz with recorder, one host [x real time]", "{:.2f}"),
    ("hil_lockstep_rtf_udp", "lockstep 500 Hz with recorder, two hosts [x real time]", "{:.2f}"),
    ("hil_missed_deadline_pct_shm", "real time 500 Hz missed deadlines, one host [%]", "{:.3f}"),
    ("hil_missed_deadline_pct_udp", "real time 500 Hz missed deadlines, two hosts [%]", "{:.3f}"),
    ("hil_bytes_per_step_udp", "bytes per step across the veth, both ways", "{:.0f}"),
)


def pingpong(count: int, hil: bool) -> dict:
    """FuselageAccel ping-pong round-trip times: one host (shared memory) or rig -> flight computer.

    Parameters
    ----------
    count : int
        Timed round trips.
    hil : bool
        Ping in the rig namespace, pong in the flight-computer namespace over the run's UDP-only
        profile (the namespaces are removed before returning); else :func:`.graph.bench_pingpong`.

    Returns
    -------
    dict
        ``round_trips_per_s``, ``rtt_p50_us``, ``rtt_p99_us``, ``count``.

    Raises
    ------
    rsra_tools.runs.netns.NetnsUnavailable
        With ``hil`` and no network namespaces (no CAP_NET_ADMIN, no iproute2, not Linux).
    RuntimeError
        If the ping fails.
    """
    from rsra_common.paths import config_dir
    from rsra_tools.runs import netns
    from rsra_tools.runs.orchestrate import NodeProcess, die_with_parent, isolated_env, \
        pick_domain_id, spawn
    from .graph import bench_pingpong
    env = isolated_env(pick_domain_id())
    if not hil:
        return bench_pingpong(env, count)
    import tempfile
    link = netns.create()
    reaper = netns.start_reaper(link)
    try:
        with tempfile.TemporaryDirectory(prefix="rsra-bench-hil-") as tmp:
            prof = netns.write_profile(link, Path(config_dir()) / netns.PROFILE_TEMPLATE,
                                       Path(tmp) / "profile.xml")
            env = dict(env, FASTDDS_DEFAULT_PROFILES_FILE=str(prof),
                       ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
            mod = [sys.executable, "-m", "rsra_tool_nodes.pingpong"]
            pong = spawn([*link.exec_prefix("fc"), *mod, "pong"], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            try:
                p = subprocess.run([*link.exec_prefix("rig"), *mod, "ping", "--count", str(count)],
                                   env=env, capture_output=True, text=True, timeout=300,
                                   preexec_fn=die_with_parent)
                if p.returncode != 0:
                    raise RuntimeError(f"ping-pong over the veth failed: {p.stderr[-500:]}")
                return json.loads(p.stdout.strip().splitlines()[-1])
            finally:
                NodeProcess("pong", "", "", popen=pong).stop(3.0)
    finally:
        link.remove()
        reaper.terminate()
        reaper.wait(5)


def _run(tmp: Path, tag: str, clock: str, duration_s: float, hil: bool) -> Path:
    from rsra_tools.runs.orchestrate import die_with_parent
    out = tmp / f"hil-{tag}-{len(list(tmp.glob(f'hil-{tag}-*')))}"
    cmd = [sys.executable, "-m", "rsra_tools.cli", "run", "--duration", str(duration_s),
           "--clock", clock, "--out", str(out), "--no-analyze"] + (["--hil", "netns"] if hil else [])
    p = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=die_with_parent,
                       timeout=600)
    if p.returncode != 0:
        raise RuntimeError(f"rsra run ({tag}) failed: {p.stderr[-800:]}")
    return out


def _sim_log(out: Path) -> str:
    return (out / "logs" / "simulator.log").read_text(errors="replace")


def bench_hil(tmp: Path, lockstep_s: float, realtime_s: float) -> dict:
    """The :data:`ROWS` figures: four ``rsra run`` graphs and two ping-pongs.

    Parameters
    ----------
    tmp : pathlib.Path
        Existing directory for the runs.
    lockstep_s, realtime_s : float
        Simulated duration of the lockstep and the real-time runs [s].

    Returns
    -------
    dict
        Every key of :data:`ROWS`; a figure whose log line is missing is None.

    Raises
    ------
    RuntimeError
        If a run or a ping-pong fails (so the two-host half without CAP_NET_ADMIN).
    """
    r: dict = {}
    for side, hil in (("shm", False), ("udp", True)):
        ls = _run(tmp, f"lockstep-{side}", "lockstep", lockstep_s, hil)
        m = _FINISHED.search(_sim_log(ls))
        r[f"hil_lockstep_rtf_{side}"] = float(m.group(2)) / float(m.group(3)) if m else None
        rt = _run(tmp, f"realtime-{side}", "realtime", realtime_s, hil)
        m = _MISSES.search(_sim_log(rt))
        r[f"hil_missed_deadline_pct_{side}"] = float(m.group(2)) if m else None
        pp = pingpong(2000, hil)
        r[f"hil_latency_p50_us_{side}"] = pp["rtt_p50_us"]
        r[f"hil_latency_p99_us_{side}"] = pp["rtt_p99_us"]
        if hil:
            bps = json.loads((rt / "run.json").read_text())["hil"].get("bytes_per_step") or {}
            r["hil_bytes_per_step_udp"] = (bps["rig_to_fc"] + bps["fc_to_rig"]) if bps else None
    return r


if __name__ == "__main__":     # python -m rsra_tools.bench.hil [LOCKSTEP_S REALTIME_S]: the rows alone
    import tempfile
    ls_s, rt_s = (float(sys.argv[1]), float(sys.argv[2])) if len(sys.argv) == 3 else (4.0, 4.0)
    with tempfile.TemporaryDirectory(prefix="rsra-bench-hil-") as d:
        print(json.dumps(bench_hil(Path(d), ls_s, rt_s), indent=1))
