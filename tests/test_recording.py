"""Recorder and replay nodes on real DDS: counts, both readers, SIGINT/SIGKILL, refusal, replay.

The recordings come from real node processes: the installed ``recorder``
executable records ``tests/helpers/runpub.py`` (every run topic at 500 Hz for
2 s, stamps k * 2 ms, known counts) over an isolated domain.
"""
import json
import signal
import subprocess
import time

import pytest

import rosproc
from rsra_common import interfaces as I

pytestmark = pytest.mark.ros

RECORDER = rosproc.executable('rsra_tool_nodes', 'recorder')
REPLAY = rosproc.executable('rsra_tool_nodes', 'replay')


def record(tmp_path, env, name='bag', stop='int', duration=2.0, extra=()):
    """Record runpub into tmp_path/name; returns (bag, published, recorder output, rc)."""
    bag = tmp_path / name
    counts = tmp_path / f'{name}_published.json'
    cmd = [RECORDER, '--ros-args', '-p', f'bag_dir:={bag}', *extra]
    with rosproc.running(cmd, tmp_path / f'{name}_rec.log', env=env) as rec:
        assert rec.wait_for_output('ready', timeout=15), rec.output()
        pub = subprocess.run(rosproc.python_helper('runpub', counts, '--duration', duration),
                             env=env, capture_output=True, text=True, timeout=40)
        assert pub.returncode == 0, pub.stderr
        published = json.loads(counts.read_text())
        assert published['acked'], published
        if stop == 'kill':
            rec.popen.send_signal(signal.SIGKILL)
            rc = rec.wait(timeout=5)
        else:
            rc = rec.interrupt(timeout=15)
        return bag, published['published'], rec.output(), rc


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('rec')
    return record(tmp, rosproc.ros_env())


def test_counts_received_equal_published(recorded):
    from rsra_tools.bag import read as bagio
    bag, published, out, rc = recorded
    assert rc == 0, out
    assert 'bag finalized' in out
    assert (bag / 'metadata.yaml').is_file()
    run = bagio.read_run(bag)
    assert not run.truncated and not run.warnings, run.warnings
    assert run.received == published          # the recorder's counts, from metadata
    assert run.messages == published          # what the bag holds
    assert set(published) == set(I.TOPICS)
    # log time = header stamp; stamps exact k * 2 ms
    acc = run.topics[I.ACCEL]
    assert list(acc['step'][:3]) == [0, 1, 2]
    assert acc.t[-1] == pytest.approx((published[I.ACCEL] - 1) * 2e-3, abs=1e-12)


def test_bag_opens_in_rosbags_anyreader(recorded):
    from pathlib import Path

    from rosbags.highlevel import AnyReader

    from rsra_tools.bag.write import stamp_ns_from_cdr
    bag, published, _, _ = recorded
    seen = {}
    with AnyReader([Path(bag)]) as reader:  # types from the bag's own definitions
        assert {c.topic: c.msgtype for c in reader.connections} == I.TOPICS
        for conn, ts, raw in reader.messages():
            if conn.topic not in seen:
                seen[conn.topic] = reader.deserialize(raw, conn.msgtype)
            assert ts == stamp_ns_from_cdr(raw)
    assert set(seen) == set(I.TOPICS)
    assert seen[I.ROTOR_STATE].n_blades == 5
    assert seen[I.CONTROLLER_STATUS].mode == 'rotor_and_filter'


def test_bag_decodes_with_mcap_ros2(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    bag, published, _, _ = recorded
    (mcap_file,) = bag.glob('*.mcap')
    first = {}
    counts = {}
    with open(mcap_file, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
        assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
        for _schema, channel, _msg, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            first.setdefault(channel.topic, decoded)
    assert counts == published
    assert first[I.SIM_STATUS].clock_mode == 'lockstep'
    assert first[I.CMD_VIBRATION].source == 'vibration_controller'
    assert len(first[I.ROTOR_STATE].mbc) == 5
    assert first[I.CLOCK].clock.sec == 0


def test_sigkill_leaves_a_readable_truncated_bag(tmp_path):
    from rsra_tools.bag import read as bagio
    bag, published, out, rc = record(tmp_path, rosproc.ros_env(), stop='kill')
    assert rc == -signal.SIGKILL
    assert not (bag / 'metadata.yaml').exists()
    run = bagio.read_run(bag)
    assert run.truncated
    # Everything up to the last flushed chunk (0.1 s chunks): the publisher
    # finished and was acknowledged before the kill, so at most the last
    # chunk period is missing.
    for topic in (I.ACCEL, I.ROTOR_STATE, I.CMD_APPLIED):
        assert run.messages[topic] >= published[topic] - 100, (topic, run.messages)
    res = subprocess.run(['rsra', 'analyze', str(bag), '--json'], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)['truncated'] is True


def test_refuses_existing_nonempty_bag_dir(tmp_path):
    bag = tmp_path / 'taken'
    bag.mkdir()
    (bag / 'metadata.yaml').write_text('precious')
    with rosproc.running([RECORDER, '--ros-args', '-p', f'bag_dir:={bag}'],
                         tmp_path / 'rec.log') as rec:
        rc = rec.wait(timeout=15)
        assert rc == 2, rec.output()
        assert 'bag_dir' in rec.output() and 'not empty' in rec.output()
    assert (bag / 'metadata.yaml').read_text() == 'precious'
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml']


def test_ready_waits_for_the_listed_publishers(tmp_path):
    """wait_for_publishers: no ``ready`` (nor the other subscriptions) before the match."""
    env = rosproc.ros_env()
    (tmp_path / 'cmd.json').write_text(json.dumps({'source': 'sas', 'step': 1}))
    cmd = [RECORDER, '--ros-args', '-p', f'bag_dir:={tmp_path / "bag"}',
           '-p', f"wait_for_publishers:=['{I.CMD_SAS}:1']"]
    with rosproc.running(cmd, tmp_path / 'rec.log', env=env) as rec:
        assert not rec.wait_for_output('ready', timeout=2.0), rec.output()
        with rosproc.running(rosproc.python_helper('pub', I.TOPICS[I.CMD_SAS], I.CMD_SAS,
                                                   tmp_path / 'cmd.json'),
                             tmp_path / 'pub.log', env=env):
            assert rec.wait_for_output('ready', timeout=30), rec.output()
            assert rec.interrupt(timeout=15) == 0, rec.output()
    bad = subprocess.run([RECORDER, '--ros-args', '-p', f'bag_dir:={tmp_path / "bag2"}', '-p',
                          "wait_for_publishers:=['/not/a/topic:1']"], env=env,
                         capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and 'wait_for_publishers' in bad.stdout + bad.stderr


def test_replay_publishes_what_was_recorded(recorded, tmp_path):
    from rsra_tools.bag import recover
    bag, published, _, _ = recorded
    env = rosproc.ros_env()
    topics = [I.CLOCK, *I.SENSOR_TOPICS]
    out = tmp_path / 'sub.json'
    # idle > the writers' heartbeat period (100 ms here, config/fastdds/one_host.xml; the
    # Fast DDS default is 3 s): a repaired sample would still be counted
    with rosproc.running(rosproc.python_helper('countsub', out, *topics, '--idle', '1.0'),
                         tmp_path / 'sub.log', env=env) as sub:
        assert sub.wait_for_output('subscribed', timeout=15), sub.output()
        t0 = time.monotonic()
        rep = subprocess.run([str(REPLAY), str(bag)], env=env,  # recorded timing, 2 s
                             capture_output=True, text=True, timeout=40)
        assert rep.returncode == 0, rep.stdout + rep.stderr
        assert sub.wait(timeout=20) == 0
    assert time.monotonic() - t0 < 20
    got = json.loads(out.read_text())
    assert got['counts'] == {t: published[t] for t in topics}
    # byte-identical republish: hash of the concatenated CDR bytes per topic
    import hashlib
    raws, _types, _store, _custom = recover.read_with_anyreader(bag)
    for t in topics:
        assert got['sha256'][t] == hashlib.sha256(b''.join(raws[t])).hexdigest(), t


def test_replay_bad_bag_exits_2(tmp_path):
    res = subprocess.run([str(REPLAY), str(tmp_path / 'nope')], env=rosproc.ros_env(),
                         capture_output=True, text=True, timeout=30)
    assert res.returncode == 2
    assert 'bag not found' in res.stdout + res.stderr


# ------------------------------------------------------------ real lockstep run

@pytest.fixture(scope='module')
def lockstep_run(tmp_path_factory):
    """`rsra run` (simulator + SAS + controller + recorder) for 2 s simulated, lockstep."""
    out = tmp_path_factory.mktemp('run') / 'r'
    res = subprocess.run(['rsra', 'run', '--duration', '2', '--out', str(out), '--no-analyze'],
                         capture_output=True, text=True, timeout=120, env=rosproc.ros_env())
    assert res.returncode == 0, res.stdout + res.stderr
    return out


def test_real_run_counts_and_replay_check_identity(lockstep_run):
    from rsra_tools.bag import read as bagio
    run = bagio.read_run(lockstep_run / 'bag')
    assert not run.truncated and not run.warnings, run.warnings
    assert run.received == run.messages
    assert run.messages[I.ACCEL] == run.messages[I.CMD_VIBRATION] == 1000
    res = subprocess.run(['rsra', 'replay-check', str(lockstep_run), '--json'],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    out = json.loads(res.stdout)
    assert out['ok'] and out['max_abs_diff_all'] <= 1e-12
    assert out['compared'] == 1000
    assert max(out['max_abs_u_recorded']) > 1e-3   # the controller was switched on


def test_replay_check_detects_a_different_controller(lockstep_run, tmp_path):
    cfg = tmp_path / 'controller.yaml'
    cfg.write_text('controller:\n  switch_on_time_s: 1.5\n')
    res = subprocess.run(['rsra', 'replay-check', str(lockstep_run), '--controller-config',
                          str(cfg)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 1, res.stdout + res.stderr
    assert 'MISMATCH' in res.stdout


def test_replay_check_bad_input(tmp_path, recorded):
    res = subprocess.run(['rsra', 'replay-check', str(tmp_path / 'nope')], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2 and 'bag not found' in res.stderr
    (tmp_path / 'empty').mkdir()
    res = subprocess.run(['rsra', 'replay-check', str(tmp_path / 'empty')], capture_output=True,
                         text=True, timeout=60)
    assert res.returncode == 2 and '.mcap' in res.stderr
