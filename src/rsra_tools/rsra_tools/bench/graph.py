"""The node graph as separate processes (lockstep and real time) and the rclpy ping-pong
baseline; figures from the simulator's log."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

from rsra_common import interfaces


def bench_pingpong(env: dict, count: int) -> dict:
    """The rclpy ping-pong baseline: a ``pong`` process and a timed ``ping`` of ``count`` round trips.

    Parameters
    ----------
    env : dict
        Process environment (its ROS domain isolates the pair).
    count : int
        Timed round trips (after 200 warm-up).

    Returns
    -------
    dict
        The ping's JSON line: ``round_trips_per_s``, ``rtt_p50_us``, ``rtt_p99_us``, ``count``.

    Raises
    ------
    RuntimeError
        If the ping fails (the end of its stderr in the message).
    subprocess.TimeoutExpired
        If the ping takes over 300 s.
    """
    from rsra_tools.runs.orchestrate import NodeProcess, die_with_parent, spawn
    pong = spawn([sys.executable, "-m", "rsra_tool_nodes.pingpong", "pong"], env=env,
                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        p = subprocess.run([sys.executable, "-m", "rsra_tool_nodes.pingpong", "ping", "--count",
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

    Parameters
    ----------
    env : dict
        Process environment.
    rate_hz : float
        Step rate [Hz].
    duration_s : float
        Simulated duration [s].
    clock : {'lockstep', 'realtime'}
    workdir : pathlib.Path
        Parent of the run's own directory (``<clock>-<rate>[-echo]-<plant>``, suffixed when
        taken) with its parameters and logs.
    echo : bool
        A command echo (zero command per step) replaces the controller, so the simulator and
        SAS shells are measured alone.
    plant : str
        Simulator plant (``"linear"`` or e.g. ``"blade_element"``).

    Returns
    -------
    dict
        ``steps``, ``wall_s``, ``steps_per_s``, ``rtf`` (simulated / wall); in real time also
        ``deadline_misses``, ``missed_deadline_pct``, ``jitter_p50_us``, ``jitter_p99_us``,
        ``jitter_max_us`` when logged.

    Raises
    ------
    RuntimeError
        If the simulator does not start or its log has no ``finished`` line.
    NodeDied, TimeoutError
        If a peer dies or is not ``ready`` within 60 s (:mod:`rsra_tools.runs.orchestrate`).
    subprocess.TimeoutExpired
        If the simulator runs past ``20 duration_s + 120`` s wall.
    """
    import yaml
    from rsra_tools.runs.orchestrate import NodeProcess, stop_all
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
            "wait_for_subscribers": [f"{interfaces.ROTOR_STATE}:1", f"{interfaces.FUSELAGE_STATE}:1"],
            "overrides_yaml": over}},
        "rsra_sas": {"ros__parameters": {"step_rate_hz": float(rate_hz), "overrides_yaml": over}},
        "vibration_controller": {"ros__parameters": {"step_rate_hz": float(rate_hz),
                                                      "clock_mode": clock}},
    }
    (out / "params.yaml").write_text(yaml.safe_dump(params))
    ros_args = ["--ros-args", "--params-file", str(out / "params.yaml")]
    vib = (NodeProcess("echo", "rsra_tool_nodes", "echo_node", ros_args, out) if echo else
           NodeProcess("controller", "vibration_controller", "controller_node", ros_args, out))
    peers = [vib, NodeProcess("sas", "rsra_sim", "sas_node", ros_args, out)]
    sim = NodeProcess("simulator", "rsra_sim", "sim_node", ros_args, out)
    try:
        for n in peers:
            n.start(env)
        for n in peers:
            n.wait_for_log(r"\bready\b", 60)
        sim.start(env)
        if sim.popen is None:
            raise RuntimeError("the simulator process did not start")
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
