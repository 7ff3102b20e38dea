"""Bag reading: synthetic rosbag2 MCAP round trip, truncation, bad input, CLI."""
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsra_tools.analysis import analyze
from rsra_tools.bag.read import TOPICS, BagError, read_run
from helpers.synthetic_run import write_synthetic_run

SRC = Path(__file__).resolve().parents[1] / 'src'


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    path, sig = write_synthetic_run(tmp_path_factory.mktemp('b') / 'run', duration=4.0,
                                    status_every=50)
    return path, sig


def _hash_dir(d):
    h = hashlib.sha256()
    for f in sorted(Path(d).rglob('*')):
        h.update(f.name.encode())
        if f.is_file():
            h.update(f.read_bytes())
    return h.hexdigest()


def test_round_trip(bag):
    path, sig = bag
    before = _hash_dir(path)
    run = read_run(path)
    assert _hash_dir(path) == before  # never writes into the input bag
    assert not run.truncated
    acc = run.topics['/rsra/fuselage/accel']
    np.testing.assert_allclose(acc.t, sig['t'], atol=1e-9)
    for ax, y in sig['accel'].items():
        np.testing.assert_array_equal(acc[ax], y)
    np.testing.assert_array_equal(run.topics['/rsra/swashplate/applied']['a1s'],
                                  sig['applied']['a1s'])
    assert run.topics['/rsra/controller/status']['enabled'].dtype == bool
    assert run.topics['/rsra/sim/status'].last.clock_mode == 'lockstep'
    assert run.messages['/rsra/fuselage/accel'] == len(sig['t'])
    assert run.received == run.messages
    assert set(run.decoder.values()) == {'numpy'}  # fixed-layout fast path everywhere


def test_fast_path_matches_rosbags(bag):
    from rsra_tools.bag import cdr_layout, recover
    raws, types, store, _ = recover.read_with_anyreader(bag[0])
    for topic in TOPICS:
        if not raws.get(topic):        # the synthetic bag writes no truth topic
            continue
        fast = cdr_layout._decode_numpy(raws[topic], types[topic], store,
                                   store.deserialize_cdr(raws[topic][0], types[topic]),
                                   store.deserialize_cdr(raws[topic][-1], types[topic]))
        slow = cdr_layout._decode_rosbags(raws[topic], types[topic], store)
        assert fast.keys() == slow.keys()
        for k in fast:
            np.testing.assert_array_equal(fast[k], slow[k])


def test_truncated(bag, tmp_path):
    src = bag[0]
    cut = tmp_path / 'cut'
    cut.mkdir()
    (cut / 'metadata.yaml').write_bytes((src / 'metadata.yaml').read_bytes())
    data = next(src.glob('*.mcap')).read_bytes()
    (cut / 'run.mcap').write_bytes(data[:int(0.6 * len(data))])
    # metadata.yaml names the original file; keep that name
    name = next(src.glob('*.mcap')).name
    (cut / 'run.mcap').rename(cut / name)
    h = _hash_dir(cut)
    run = read_run(cut)
    assert _hash_dir(cut) == h
    assert run.truncated and any('truncated' in w for w in run.warnings)
    n = run.messages['/rsra/fuselage/accel']
    assert 0 < n < len(bag[1]['t'])
    res = analyze(run)
    assert res['truncated'] is True and res['axes']['p_dot']['n_rev_before'] > 0
    # killed before metadata.yaml was written: only the .mcap
    (cut / 'metadata.yaml').unlink()
    run2 = read_run(cut)
    assert run2.truncated and run2.messages == run.messages


def test_missing_empty_corrupt(tmp_path):
    with pytest.raises(BagError, match='not found'):
        read_run(tmp_path / 'nope')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match='no metadata.yaml or .mcap'):
        read_run(tmp_path / 'empty')
    (tmp_path / 'zero').mkdir()
    (tmp_path / 'zero' / 'x.mcap').write_bytes(b'')
    with pytest.raises(BagError, match='empty'):
        read_run(tmp_path / 'zero')
    (tmp_path / 'junk').mkdir()
    (tmp_path / 'junk' / 'x.mcap').write_bytes(b'this is not an mcap file at all' * 10)
    with pytest.raises(BagError, match='corrupt'):
        read_run(tmp_path / 'junk')


def test_missing_topic(tmp_path):
    topics = {k: v for k, v in TOPICS.items() if k != '/rsra/rotor/state'}
    path, _ = write_synthetic_run(tmp_path / 'r', duration=0.5, topics=topics)
    with pytest.raises(BagError, match='/rsra/rotor/state'):
        read_run(path)


def _cli(*args):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC / 'rsra_tools'), str(SRC / 'rsra_common'), os.environ.get('PYTHONPATH', '')]))
    return subprocess.run([sys.executable, '-m', 'rsra_tools.cli', 'analyze', *map(str, args)],
                          capture_output=True, text=True, env=env, timeout=60)


def test_cli_json_and_report(bag, tmp_path):
    p = _cli(bag[0], '--json', '--report', tmp_path / 'r.md')
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)  # exactly one JSON object on stdout
    assert res['truncated'] is False and 'p_dot' in res['axes']
    text = (tmp_path / 'r.md').read_text()
    assert 'time_histories.png' in text and 'psd.png' in text
    assert (tmp_path / 'r_plots' / 'psd.png').stat().st_size > 1000
    bad = _cli(tmp_path / 'missing', '--json')
    assert bad.returncode == 2 and 'not found' in bad.stderr and bad.stdout == ''


def test_cli_accepts_the_run_directory(bag, tmp_path):
    """`rsra analyze RUNDIR` on what `rsra run --out RUNDIR` writes (RUNDIR/bag beside
    run.json) analyses RUNDIR/bag, exactly as naming the bag does; a directory with neither
    a bag of its own nor a bag/ is still refused (exit 2, "not a rosbag2 bag")."""
    import shutil
    rundir = tmp_path / 'RUN'
    shutil.copytree(bag[0], rundir / 'bag')
    (rundir / 'run.json').write_text('{}')
    via_run = _cli(rundir, '--json')
    assert via_run.returncode == 0, via_run.stderr
    direct = _cli(rundir / 'bag', '--json')
    assert direct.returncode == 0, direct.stderr
    a, b = json.loads(via_run.stdout), json.loads(direct.stdout)
    assert a['bag'] == str(rundir / 'bag')
    assert a == b
    (tmp_path / 'empty').mkdir()
    bad = _cli(tmp_path / 'empty', '--json')
    assert bad.returncode == 2 and 'not a rosbag2 bag' in bad.stderr
