"""The node trio (simulator, SAS, controller) plus recorder as real processes over real DDS.

One lockstep hover run per module (``rsra run``, the main job) is shared by the
acceptance checks; the fault tests start their own graphs.
"""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from conftest import REPO

RSRA = [sys.executable, "-m", "rsra_tools.cli"]


def _rsra(*args, timeout=300, env=None):
    return subprocess.run([*RSRA, *args], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO, env=env)


@pytest.fixture(scope="module")
def hover_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hover") / "run"
    p = _rsra("run", "--scenario", "hover", "--duration", "4", "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr[-3000:]
    return out, json.loads(p.stdout), p


def test_main_job_attenuates_n_rev_by_40_db(hover_run):
    out, result, p = hover_run
    assert result["switch_on_s"] == pytest.approx(1.0, abs=0.01)
    assert result["judged_on"] == "truth"          # the exact accelerations, realistic sensors
    for ax in ("p_dot", "q_dot", "w_dot"):
        a = result["axes"][ax]
        print(f"{ax}: {a['n_rev_before']:.4g} -> {a['n_rev_after']:.3g} {a['unit']} "
              f"({a['attenuation_db']:.1f} dB), 2N/rev {a['two_n_rev_change_db']:+.2f} dB, "
              f"tau {result['time_constant_s'][ax]:.3f} s")
        assert a["attenuation_db"] >= 40.0
        assert abs(a["two_n_rev_change_db"]) <= 3.0
        assert result["time_constant_s"][ax] <= 0.3
    assert result["truncated"] is False


def test_recorder_received_everything(hover_run):
    out, result, _ = hover_run
    n = 2000
    for topic in ("/rsra/fuselage/accel", "/rsra/rotor/state", "/rsra/fuselage/state",
                  "/rsra/swashplate/sas", "/rsra/swashplate/vibration",
                  "/rsra/swashplate/applied", "/rsra/controller/status", "/clock",
                  "/rsra/truth/accel"):
        assert result["messages"][topic] >= n, topic
    assert result["received"], "the bag carries no received counts (recorder metadata)"
    assert set(result["received"]) == set(result["messages"])
    for topic, count in result["received"].items():
        assert count == result["messages"][topic], topic


def test_no_output_beyond_authority(hover_run):
    from rsra_tools.bag.read import read_run
    out, _, _ = hover_run
    run = read_run(out / "bag")
    ctl = json.loads((out / "run.json").read_text())["controller"]
    vib = run.topics["/rsra/swashplate/vibration"]
    for i, ch in enumerate(("b1s", "theta_c", "a1s", "theta_tr")):
        assert np.max(np.abs(vib.fields[ch])) <= ctl["authority_rad"][i]
    assert np.all(vib.fields["theta_tr"] == 0.0)  # tail rotor channel not implemented (paper)


def test_lockstep_graph_equals_in_process_run(hover_run, tmp_path):
    """The node shells add nothing and lose nothing: same streams to 1e-12 (in fact exactly)."""
    from rsra_tools.bag.read import read_run
    out, _, _ = hover_run
    p = _rsra("run", "--scenario", "hover", "--duration", "4", "--inproc", "--no-analyze",
              "--out", str(tmp_path / "inproc"))
    assert p.returncode == 0, p.stderr
    ros = read_run(out / "bag")
    inp = read_run(tmp_path / "inproc" / "bag")
    checks = {
        "/rsra/fuselage/accel": ("u_dot", "v_dot", "w_dot", "p_dot", "q_dot", "r_dot"),
        "/rsra/rotor/state": ("mbc", "mbc_rate", "blade_flap", "azimuth"),
        "/rsra/swashplate/sas": ("b1s", "theta_c", "a1s", "theta_tr"),
        "/rsra/swashplate/vibration": ("b1s", "theta_c", "a1s", "theta_tr"),
        "/rsra/swashplate/applied": ("b1s", "theta_c", "a1s", "theta_tr"),
        "/rsra/truth/accel": ("u_dot", "w_dot", "p_dot", "q_dot", "mean", "velocity"),
    }
    worst = 0.0
    for topic, fields in checks.items():
        a, b = ros.topics[topic], inp.topics[topic]
        # Every ROS message against the in-process message of its step: a lockstep graph may
        # repeat step 0 while peers finish discovery, and every repeat must be identical.
        sb, ib = np.unique(b.fields["step"], return_index=True)
        assert len(sb) == len(b.fields["step"]), topic          # in process: one per step
        steps = np.asarray(a.fields["step"])
        assert np.array_equal(np.unique(steps), sb), topic       # same steps, none missing
        assert np.all(np.diff(steps) >= 0), topic                # in order; repeats adjacent
        rows = ib[np.searchsorted(sb, steps)]
        for f in fields:
            d = np.max(np.abs(np.asarray(a.fields[f]) - np.asarray(b.fields[f])[rows]))
            worst = max(worst, float(d))
            assert d <= 1e-12, (topic, f, d)
    print(f"largest ROS vs in-process difference over every message: {worst:.3g}")


def test_bad_input_refused_before_any_process(tmp_path):
    for args, needle in ((["--scenario", "no_such"], "--scenario"),
                         (["--duration", "0"], "--duration"),
                         (["--clock", "lockstep", "--duration", "-3"], "--duration"),
                         (["--inproc", "--clock", "realtime"], "--clock")):
        p = _rsra("run", *args, "--out", str(tmp_path / "x"))
        assert p.returncode == 2 and needle in p.stderr, p.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"duration_s": 1.0, "colour": "red"}))
    p = _rsra("run", "--scenario", str(bad), "--out", str(tmp_path / "y"))
    assert p.returncode == 2 and "colour" in p.stderr
    ro = tmp_path / "ro"
    ro.mkdir()
    (ro / "keep").write_text("recorded")
    p = _rsra("run", "--out", str(ro))
    assert p.returncode == 2 and "--out" in p.stderr and (ro / "keep").read_text() == "recorded"
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())


def test_node_death_stops_run_names_node_keeps_bag(tmp_path):
    """rsra run: the controller is killed mid-run -> non-zero exit, node named, partial bag."""
    from rsra_tools.bag.read import read_run
    out = tmp_path / "run"
    proc = subprocess.Popen([*RSRA, "run", "--duration", "30", "--out", str(out), "--no-analyze"],
                            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        log = out / "logs" / "simulator.log"
        while time.monotonic() < deadline:
            if log.exists() and "running" in log.read_text(errors="replace"):
                break
            time.sleep(0.1)
        else:
            pytest.fail("graph did not start")
        time.sleep(1.0)
        pid = _pid_of("controller_node", out)
        os.kill(pid, signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode not in (0, None)
    assert "controller" in stderr and "died" in stderr
    run = read_run(out / "bag")
    assert len(run.topics["/rsra/fuselage/accel"].t) > 100


def _pid_of(exe: str, out) -> int:
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            cmd = open(f"/proc/{d}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        if any(c.endswith(exe.encode()) for c in cmd) and str(out).encode() in b" ".join(cmd):
            return int(d)
    raise LookupError(exe)


import contextlib


@contextlib.contextmanager
def graph(tmp_path, duration_s, sim_extra=None):
    """Simulator + SAS + controller + recorder as separate processes, torn down always."""
    from rsra_tools.runs.params_yaml import node_parameters
    from rsra_tools.runs.orchestrate import NodeProcess, isolated_env
    from rsra_tools.runs.scenario import load_scenario
    from vibration_controller.design import design_from_file
    from vibration_controller.gains import Gains
    import rosproc
    sc = load_scenario("hover", duration_s=duration_s)
    gains = tmp_path / "gains.json"
    Gains.from_design(design_from_file(sc.model_file)).save(gains)
    params = node_parameters(sc, tmp_path, gains)
    params["rsra_simulator"]["ros__parameters"].update(sim_extra or {})
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    env = isolated_env(rosproc.next_domain_id())
    args = ["--ros-args", "--params-file", str(tmp_path / "params.yaml")]
    logs = tmp_path / "logs"
    # Stopped last, after the producers (as rsra run does): no drain for lingering publishers
    # of a killed node.
    rec_args = [*args, "-p", "stop_drain_s:=0.0"]
    nodes = {name: NodeProcess(name, pkg, exe, rec_args if exe == "recorder" else args, logs)
             for name, pkg, exe in (
        ("recorder", "rsra_tools", "recorder"),
        ("controller", "vibration_controller", "controller_node"),
        ("sas", "rsra_sim", "sas_node"),
        ("simulator", "rsra_sim", "sim_node"))}
    try:
        for name in ("recorder", "controller", "sas"):
            nodes[name].start(env)
        for name in ("recorder", "controller", "sas"):
            nodes[name].wait_for_log(r"\bready\b", 60)
        nodes["simulator"].start(env)
        nodes["simulator"].wait_for_log(r"\brunning\b", 60)
        yield nodes
    finally:
        for name in ("simulator", "controller", "sas", "recorder"):
            nodes[name].stop()


@pytest.fixture
def trio(tmp_path):
    with graph(tmp_path, 6.0) as nodes:
        yield nodes, tmp_path


def test_watchdog_and_nonfinite_input_in_closed_loop(tmp_path):
    """Sensor faults injected by the simulator: a NaN sample, then the accelerometer stops."""
    from rsra_tools.bag.read import read_run
    # 2.1 s: after the drop at 2.0 s every step waits out the controller's lockstep grace
    # (0.05 s wall) for the missing accelerations; the trip (2.012 s) and the fade (0.02 s)
    # need 0.04 s of it, the rest would only cost wall time
    with graph(tmp_path, 2.1, {"fault_nan_accel_at_s": 1.5,
                               "fault_drop_accel_after_s": 2.0}) as nodes:
        sim = nodes["simulator"]
        sim.popen.wait(timeout=120)
        assert sim.returncode == 0, sim.tail()
        nodes["controller"].stop()
        nodes["sas"].stop()
        nodes["recorder"].stop()
    run = read_run(tmp_path / "bag")
    st = run.topics["/rsra/controller/status"]
    t = st.t
    nonfinite = st.fields["nonfinite_input"].astype(bool)
    assert np.any(nonfinite) and np.all(np.abs(t[nonfinite] - 1.5) < 0.003)
    stale = st.fields["stale"].astype(bool)
    assert not np.any(stale[t < 2.0])
    first_stale = t[stale].min()
    assert 2.0 < first_stale <= 2.0 + 6 * 0.002 + 1e-9     # stale_after_periods = 5
    assert st.fields["stale_events"][-1] == 1
    vib = run.topics["/rsra/swashplate/vibration"]
    assert np.all(np.isfinite([vib.fields[c] for c in ("b1s", "theta_c", "a1s", "theta_tr")]))
    # Faded to zero within fade_time_s (0.02 s) of the trip, flagged stale_hold.
    after = vib.t > first_stale + 0.02 + 1e-9
    assert np.all(vib.fields["a1s"][after] == 0.0) and np.all(vib.fields["stale_hold"][after])
    # The controller kept answering: no lockstep timeouts.
    assert run.topics["/rsra/sim/status"].fields["lockstep_timeouts"][-1] == 0


def test_controller_killed_sim_continues_on_sas(trio):
    from rsra_tools.bag.read import read_run
    nodes, out = trio
    sim = nodes["simulator"]
    time.sleep(1.5)
    os.killpg(nodes["controller"].popen.pid, signal.SIGKILL)
    sim.popen.wait(timeout=120)
    assert sim.returncode == 0, sim.tail()
    assert "no publisher any more" in sim.log_text()
    nodes["sas"].stop()
    assert nodes["recorder"].stop() == 0
    run = read_run(out / "bag")
    assert not run.truncated
    n_steps = 6 * 500
    assert len(np.unique(run.topics["/rsra/fuselage/accel"].fields["step"])) == n_steps
    assert len(np.unique(run.topics["/rsra/swashplate/sas"].fields["step"])) == n_steps
    vib = np.unique(run.topics["/rsra/swashplate/vibration"].fields["step"])
    assert 0 < len(vib) < n_steps
    status = run.topics["/rsra/sim/status"]
    assert status.fields["stale_commands"][-1] >= 1          # the stale-command path was taken
    applied = run.topics["/rsra/swashplate/applied"]
    a_steps = applied.fields["step"]
    assert np.all(applied.fields["stale_hold"][a_steps > vib.max() + 10])
    # The vibration controller's last command decayed away: only the SAS acts at the end.
    sas = run.topics["/rsra/swashplate/sas"]
    sas_a1s = dict(zip(sas.fields["step"].tolist(), sas.fields["a1s"].tolist()))
    tail = a_steps >= n_steps - 100
    diff = [abs(a - sas_a1s[int(k)]) for k, a in zip(a_steps[tail], applied.fields["a1s"][tail])]
    assert max(diff) < 1e-6
