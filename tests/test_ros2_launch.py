"""The real ROS 2 CLI against this tree: ``ros2 launch rsra_bringup`` and ``ros2 run``.

Issue 15's acceptance item: the real ``ros2 launch rsra_bringup rsra_hover.launch.py``
ends by itself after a finite run (the simulator's ``duration_s``), every node process is
gone, and the bag is complete (every per-step topic holds duration x rate messages, steps
0..N-1). The ROS 2 launch system and ros2cli are not on PyPI, so these tests skip, saying
why, unless a ``ros2`` with the ``launch`` verb is on PATH (a real Kilted install, or a
local prefix as in docs/notes/launch.md); they never fail for its absence.
"""
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

import rosproc
from rsra_common import interfaces

pytestmark = pytest.mark.ros

DURATION_S = 3.0
#: Bound on the whole launch (discovery ~3 s, run ~2 s, final acknowledgements up to
#: 4 s, shutdown < 1 s; measured 5-12 s on the shared 2-core machine).
LAUNCH_BOUND_S = 45.0
#: Topics with one message per simulator step (SimulatorStatus: one per 50 steps + 1).
PER_STEP = (interfaces.CLOCK, interfaces.ACCEL, interfaces.FUSELAGE_STATE, interfaces.ROTOR_STATE, interfaces.CMD_SAS, interfaces.CMD_VIBRATION,
            interfaces.CMD_APPLIED, interfaces.CONTROLLER_STATUS, interfaces.TRUTH)


def test_launch_file_imports_of_this_project_resolve():
    """Runs everywhere (no ROS 2 CLI needed): the launch file's own ``from rsra_* import``
    names exist, so a moved module breaks CI here, not only the skipped tests below
    (tests/test_packaging.py only compiles the file)."""
    import ast
    import importlib
    import importlib.util

    from conftest import REPO
    launch = REPO / 'src' / 'rsra_bringup' / 'launch' / 'rsra_hover.launch.py'
    tree = ast.parse(launch.read_text(), str(launch))
    found = 0
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module.split('.')[0].startswith('rsra'):
            mod = importlib.import_module(node.module)
            for alias in node.names:   # an attribute, or a submodule (`from pkg import mod`)
                assert (hasattr(mod, alias.name) or importlib.util.find_spec(
                    f'{node.module}.{alias.name}') is not None), f'{node.module}.{alias.name}'
                found += 1
    assert found >= 4


def test_one_host_launch_gets_the_one_host_profile():
    """A one-host launch gives every node the shipped one-host Fast DDS profile (as `rsra
    run` does), unless the caller's environment names its own; the launch file's graph
    calls it for the one-host branch (a real launch cannot run here: ros2cli is not on PyPI)."""
    import ast

    from conftest import REPO
    from rsra_tools.runs.orchestrate import one_host_env
    shipped = REPO / 'config' / 'fastdds' / 'one_host.xml'
    got = one_host_env({'PATH': '/bin'})
    assert Path(got['FASTDDS_DEFAULT_PROFILES_FILE']).read_bytes() == shipped.read_bytes()
    assert set(got) == {'FASTDDS_DEFAULT_PROFILES_FILE'}
    assert one_host_env({'FASTDDS_DEFAULT_PROFILES_FILE': '/mine.xml'}) == {
        'FASTDDS_DEFAULT_PROFILES_FILE': '/mine.xml'}
    launch = REPO / 'src' / 'rsra_bringup' / 'launch' / 'rsra_hover.launch.py'
    graph = next(n for n in ast.walk(ast.parse(launch.read_text()))
                 if isinstance(n, ast.FunctionDef) and n.name == '_graph')
    calls = [n for n in ast.walk(graph) if isinstance(n, ast.Call)
             and getattr(n.func, 'id', None) == 'one_host_env']
    assert calls, 'the launch graph does not set the one-host profile'


def _ros2_or_skip():
    ros2 = shutil.which('ros2')
    if ros2 is None:
        pytest.skip('the real ROS 2 CLI is not installed (no `ros2` on PATH: it comes with a '
                    'ROS 2 install such as /opt/ros/kilted, not with the PyPI wheels)')
    p = subprocess.run([ros2, 'launch', '--help'], capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        pytest.skip(f'`ros2` ({ros2}) has no working `launch` verb (ros2launch/launch_ros '
                    f'not installed): {(p.stderr or p.stdout).strip()[-300:]}')
    return ros2


@pytest.fixture(scope='module')
def ros2():
    return _ros2_or_skip()


def _launch(ros2, tmp_path, name, *launch_args):
    """Run ``ros2 launch rsra_bringup rsra_hover.launch.py ARGS`` to its end, or fail.

    Returns (exit code, wall seconds, output, pids of the node processes launch started).
    The launch runs in its own process group; after it exits the group must be empty.
    """
    cmd = [ros2, 'launch', 'rsra_bringup', 'rsra_hover.launch.py', *launch_args]
    with rosproc.running(cmd, tmp_path / f'{name}.log', env=rosproc.ros_env(),
                         cwd=tmp_path) as proc:
        t0 = time.monotonic()
        try:
            rc = proc.wait(timeout=LAUNCH_BOUND_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f'ros2 launch did not end by itself within {LAUNCH_BOUND_S:g} s:\n'
                        + proc.output()[-4000:])
        wall = time.monotonic() - t0
        out = proc.output()
        pids = [int(p) for p in re.findall(r'process started with pid \[(\d+)\]', out)]
        with pytest.raises(ProcessLookupError):   # nothing left in launch's process group
            os.killpg(proc.pid, 0)
    return rc, wall, out, pids


def _gone(pid):
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0] == 'Z'   # a zombie has exited
    except FileNotFoundError:
        return True


def test_ros2_launch_ends_by_itself_with_a_complete_bag(ros2, tmp_path):
    from rsra_tools.bag import read as bagio
    bag = tmp_path / 'launch-hover'
    rc, wall, out, pids = _launch(ros2, tmp_path, 'launch', f'duration_s:={DURATION_S:g}',
                                  f'bag_dir:={bag}')
    print(f'ros2 launch ... duration_s:={DURATION_S:g}: exit {rc} after {wall:.1f} s')
    assert rc == 0, out[-4000:]
    assert len(pids) == 4, out[-4000:]               # recorder, controller, SAS, simulator
    assert all(_gone(p) for p in pids), pids
    assert 'bag finalized' in out
    run = bagio.read_run(bag)
    assert not run.truncated and not run.warnings, run.warnings
    rate = float(run.topics[interfaces.SIM_STATUS]['step_rate_hz'][-1])
    n = round(DURATION_S * rate)
    for topic in PER_STEP:
        assert run.messages.get(topic) == n, (topic, run.messages)
    assert run.messages[interfaces.SIM_STATUS] == n // 50 + 1
    assert list(run.topics[interfaces.ACCEL]['step']) == list(range(n))
    assert run.received == run.messages               # the recorder's own counts agree
    res = subprocess.run(['rsra', 'analyze', str(bag), '--json'], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]


def test_ctrl_c_stops_ros2_launch_with_a_complete_bag(ros2, tmp_path):
    """Ctrl-C (SIGINT to launch's whole process group, as a terminal sends it) mid-run.

    Every node gets SIGINT at once; the recorder records on until the simulator's last
    step and final status are in (recorder ``stop_drain_s``), so the bag ends complete
    at the step the simulator stopped at.
    """
    import signal

    from rsra_tools.bag import read as bagio
    bag = tmp_path / 'ctrl-c'
    cmd = [ros2, 'launch', 'rsra_bringup', 'rsra_hover.launch.py', 'duration_s:=0',
           f'bag_dir:={bag}']
    with rosproc.running(cmd, tmp_path / 'ctrl-c.log', env=rosproc.ros_env(),
                         cwd=tmp_path) as proc:
        assert proc.wait_for_output('running', timeout=LAUNCH_BOUND_S), proc.output()[-4000:]
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGINT)
        t0 = time.monotonic()
        try:
            rc = proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            pytest.fail('ros2 launch did not stop within 20 s of Ctrl-C:\n' + proc.output()[-4000:])
        stop_s = time.monotonic() - t0
        out = proc.output()
        with pytest.raises(ProcessLookupError):
            os.killpg(proc.pid, 0)
    print(f'Ctrl-C: ros2 launch exit {rc} after {stop_s:.1f} s')
    assert rc == 0, out[-4000:]
    assert 'has died' not in out, out[-4000:]         # every node finished cleanly
    run = bagio.read_run(bag)
    assert not run.truncated and not run.warnings, run.warnings
    status = run.topics[interfaces.SIM_STATUS]
    assert status.last.message.startswith('interrupted: '), status.last.message
    k = int(status['step'][-1])                       # steps the simulator completed
    assert k > 100
    assert run.messages[interfaces.SIM_STATUS] == k // 50 + 1  # the final status is in the bag
    for topic in (interfaces.CMD_APPLIED, interfaces.TRUTH):            # one per completed step
        assert run.messages[topic] == k, (topic, run.messages)
    n = run.messages[interfaces.ACCEL]       # + the sensors of the step it stopped in (seen: always)
    assert n in (k, k + 1), (k, run.messages)
    for topic in (interfaces.CLOCK, interfaces.FUSELAGE_STATE, interfaces.ROTOR_STATE):
        assert run.messages[topic] == n, (topic, k, run.messages)
    assert list(run.topics[interfaces.ACCEL]['step']) == list(range(n))
    # The controller and the SAS got the same SIGINT and may stop answering a few steps
    # before the simulator notices its own (it then goes on without them): their topics
    # hold every step from 0 up to where they stopped, no gap.
    for topic in (interfaces.CMD_SAS, interfaces.CMD_VIBRATION, interfaces.CONTROLLER_STATUS):
        steps = list(run.topics[topic]['step'])
        assert steps == list(range(len(steps))), topic
        assert k - 100 <= len(steps) <= k + 1, (topic, k, len(steps))


def test_ros2_launch_fails_when_the_simulator_fails(ros2, tmp_path):
    """A simulator that refuses its parameters ends the launch with exit code 1, not 0."""
    from rsra_common.paths import config_path
    params = tmp_path / 'bad.yaml'
    text = config_path('params/rsra.yaml').read_text()
    params.write_text(text.replace('clock_mode: lockstep', 'clock_mode: bogus', 1))
    assert params.read_text() != text
    rc, wall, out, pids = _launch(ros2, tmp_path, 'bad', f'params_file:={params}',
                                  f'bag_dir:={tmp_path / "bag"}')
    assert rc == 1, out[-4000:]
    assert 'the simulator exited with code 2 (bad parameter)' in out, out[-4000:]
    assert all(_gone(p) for p in pids), pids


def test_ros2_launch_without_recorder_ends_by_itself(ros2, tmp_path):
    rc, wall, out, pids = _launch(ros2, tmp_path, 'norec', 'record:=false', 'duration_s:=1')
    assert rc == 0, out[-4000:]
    assert len(pids) == 3, out[-4000:]               # controller, SAS, simulator
    assert all(_gone(p) for p in pids), pids
    assert 'finished: 500 steps' in out
    assert not list(tmp_path.glob('runs*')), 'record:=false must not create a bag'


def test_ros2_run_finds_the_executables(ros2, tmp_path):
    env = rosproc.ros_env()
    p = subprocess.run([ros2, 'run', 'rsra_tools', 'rsra', '--help'], capture_output=True,
                       text=True, timeout=60, env=env)
    assert p.returncode == 0 and 'analyze' in p.stdout, p.stderr
    # The simulator alone (no lockstep peers) runs its finite duration and exits 0.
    p = subprocess.run([ros2, 'run', 'rsra_sim', 'sim_node', '--ros-args', '-p',
                        'duration_s:=0.5', '-p', "lockstep_sources:=['']"],
                       capture_output=True, text=True, timeout=60, env=env, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    assert 'finished: 250 steps' in p.stdout + p.stderr
