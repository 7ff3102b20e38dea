"""Truth judging, fixed windows, standard errors and floors on real synthetic MCAP bags.

The bags come from :mod:`synthetic_run` (closed-form truth
accelerations at M points per step, their step means and the integrated
velocities), read back through :func:`rsra_tools.bag.read.read_run`. The
independent check at the end (:mod:`velocity_check`) reads the bag with plain
rosbags and numpy only.
"""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rsra_tools.analysis import AXES, analyze, fixed_windows
from rsra_tools.bag.read import read_run
from rsra_tools.commands.analyze import summary_table
from rsra_tools.analysis.report import markdown_report
from helpers.synthetic_run import DEFAULT_NREV, write_synthetic_run

SRC = Path(__file__).resolve().parents[1] / 'src'
OMEGA, NB = 22.6, 5
REV = 2 * math.pi / OMEGA
#: Topics a judging test needs (keeps the bags small).
LEAN = {'/rsra/fuselage/accel': 'rsra_msgs/msg/FuselageAccel',
        '/rsra/rotor/state': 'rsra_msgs/msg/RotorState',
        '/rsra/controller/status': 'rsra_msgs/msg/ControllerStatus',
        '/rsra/swashplate/applied': 'rsra_msgs/msg/SwashplateCommand',
        '/rsra/truth/accel': 'rsra_msgs/msg/TruthAccel'}
WEIGHTED = ('w_dot', 'p_dot', 'q_dot')


def _bag(tmp_path, name, topics=LEAN, **kw):
    kw.setdefault('omega', OMEGA)
    path, sig = write_synthetic_run(tmp_path / name, topics=topics, **kw)
    return path, sig


@pytest.fixture(scope='module')
def truth_bag(tmp_path_factory):
    """Truth 26 dB on the weighted axes; the sensed channel is 10x noisier."""
    return _bag(tmp_path_factory.mktemp('t'), 'run', topics=None, duration=3.0, noise=0.05,
                truth_noise=0.005)


def test_truth_topic_decoded_bit_for_bit(truth_bag):
    path, sig = truth_bag
    run = read_run(path)
    tr = run.topics['/rsra/truth/accel']
    assert run.decoder['/rsra/truth/accel'] == 'numpy'   # fixed-layout fast path
    for ax in AXES:
        np.testing.assert_array_equal(tr[ax], sig['truth']['samples'][ax])
    np.testing.assert_array_equal(tr['velocity'], sig['truth']['velocity'])
    np.testing.assert_array_equal(tr['mean'], sig['truth']['mean'])
    # the synthetic truth is self-consistent: step mean of the samples ~ velocity change / dt
    dv = np.diff(sig['truth']['velocity'][:, 3]) * 500.0
    np.testing.assert_allclose(dv, sig['truth']['mean'][:-1, 3], rtol=1e-9, atol=1e-12)
    # ... and the M-point left Riemann sum of the samples is within its error bound
    # max|a'| dt / (2 M), max|a'| <= A (1 + 2 * 0.3) N Omega
    bound = DEFAULT_NREV['p_dot'] * 1.6 * NB * OMEGA / 500.0 / (2 * sig['truth']['points'])
    err = sig['truth']['samples']['p_dot'].mean(axis=1) - sig['truth']['mean'][:, 3]
    assert np.max(np.abs(err)) <= bound


def test_windows_fixed_whole_revolutions():
    warn = []
    w = fixed_windows(0.0, 4.0, 1.0, OMEGA, warnings=warn)
    nb = math.floor(1.0 / REV)
    assert w.before == pytest.approx((1.0 - nb * REV, 1.0))
    assert w.after == pytest.approx((2.0, 2.0 + nb * REV))
    assert (w.n_rev_before, w.n_rev_after) == (nb, nb) and not warn
    # clipped to the data start, still whole revolutions
    w = fixed_windows(0.5, 4.0, 1.0, OMEGA, warnings=warn)
    assert w.before == pytest.approx((1.0 - REV, 1.0)) and 'clipped' in warn[-1]
    # open loop: the level window is the last whole revolutions of the run
    w = fixed_windows(0.0, 4.0, None, OMEGA)
    assert w.before == pytest.approx((4.0 - nb * REV, 4.0)) and w.after is None
    with pytest.raises(ValueError, match='after_s'):
        fixed_windows(0.0, 4.0, 1.0, OMEGA, after_s=0.1)


def test_judged_on_truth_with_sensed_beside(truth_bag):
    path, sig = truth_bag
    res = analyze(read_run(path))
    json.dumps(res, allow_nan=False)
    assert res['judged_on'] == 'truth'
    assert res['windows']['before'] == pytest.approx([1.0 - 3 * REV, 1.0])
    assert res['windows']['after'] == pytest.approx([2.0, 2.0 + 3 * REV])
    keys = {'n_rev_before', 'n_rev_after', 'attenuation_db', 'floor_db', 'floor_limited',
            'n_rev_before_se', 'n_rev_after_se', 'two_n_rev_change_db', 'unit'}
    for ax in AXES:
        e = res['axes'][ax]
        assert keys <= set(e) and keys <= set(e['sensed'])
        assert e['n_rev_before'] == pytest.approx(DEFAULT_NREV[ax], rel=0.01)
        # the sensed channel's sensor noise is 10x the truth's process noise
        assert e['sensed']['n_rev_before_se'] > 3 * e['n_rev_before_se']
    env = 0.05 + 0.95 * math.exp(-1.0 / 0.1)   # envelope at the after window
    for ax in WEIGHTED:
        e = res['axes'][ax]
        assert e['attenuation_db'] == pytest.approx(-20 * math.log10(env), abs=0.3)
        assert e['floor_limited'] is False
        assert abs(e['sensed']['attenuation_db'] - e['attenuation_db']) < 2.5
    text = summary_table(res)
    assert 'Judged on the truth channel' in text and 'N/rev before (sensed)' in text
    # 2N/rev stays (truth) and the fitted amplitudes are inside a few standard errors
    p = res['axes']['p_dot']
    assert abs(p['two_n_rev_change_db']) < 0.1
    assert abs(p['n_rev_before'] - DEFAULT_NREV['p_dot']) < 4 * p['n_rev_before_se'] + 1e-4


def test_pre_truth_bag_falls_back_to_sensed(tmp_path):
    path, _ = _bag(tmp_path, 'old', duration=3.0, truth_points=None, noise=0.01)
    res = analyze(read_run(path))
    assert res['judged_on'] == 'sensed'
    assert any('no /rsra/truth/accel' in w for w in res['warnings'])
    p = res['axes']['p_dot']
    assert p['sensed']['attenuation_db'] == p['attenuation_db'] > 20
    assert 'no truth topic' in markdown_report(res)


def test_noise_floor_reported_as_bound(tmp_path):
    """Residual N/rev 0: the after level is noise; the attenuation is the one-sided 95 % bound
    ("≥ X dB at 95 %"), in place of the noise-floor figure 20 log10(before / 3 se)."""
    sigma = 0.01
    path, _ = _bag(tmp_path, 'floor', duration=3.0, truth_noise=sigma,
                   residual={'w_dot': 0.0, 'p_dot': 0.0, 'q_dot': 0.0})
    res = analyze(read_run(path))
    n_steps = 3 * REV * 500.0
    # held white noise of std sigma*A: se = sigma A sqrt(2/n_steps) near N/rev
    closed = 20 * math.log10(1 / (3 * sigma * math.sqrt(2 / n_steps)))
    for ax in WEIGHTED:
        e = res['axes'][ax]
        assert e['floor_limited'] is True and e['bound'] == 'lower_95'
        lo, hi = e['attenuation_ci95_db']
        assert hi is None and lo < e['attenuation_db']
        assert e['n_rev_after_ci95'][0] == 0.0
        assert e['n_rev_after'] < 3 * e['n_rev_after_se']
    # one window's se is itself uncertain (~17 %, 1.4 dB): compare the 3 axes' mean
    assert np.mean([res['axes'][a]['floor_db'] for a in WEIGHTED]) == pytest.approx(closed,
                                                                                  abs=1.5)
    assert res['axes']['r_dot']['floor_limited'] is False
    assert res['axes']['r_dot']['bound'] == 'two_sided'
    assert '≥ ' in summary_table(res) and 'at 95 %' in summary_table(res)


@pytest.mark.parametrize("k_se", [1.5, 3.5, 8.0])
def test_a_residual_above_zero_is_bounded_or_bracketed_truthfully(tmp_path, k_se):
    """Residual N/rev of k_se standard errors: the 95 % statement (interval or one-sided
    bound) contains the true attenuation 20 log10(before / residual); the old 3-se floor
    printed a figure above the truth at 3.5 se in a fifth of the windows."""
    sigma = 0.01
    n_steps = 3 * REV * 500.0
    se = sigma * math.sqrt(2 / n_steps)                  # per unit N/rev level
    path, _ = _bag(tmp_path, f'res{k_se}', duration=3.0, truth_noise=sigma,
                   residual={'w_dot': k_se * se, 'p_dot': k_se * se, 'q_dot': k_se * se})
    res = analyze(read_run(path))
    truth = 20 * math.log10(1 / (k_se * se))
    for ax in WEIGHTED:
        e = res['axes'][ax]
        lo, hi = e['attenuation_ci95_db']
        assert lo <= truth and (hi is None or truth <= hi), (ax, lo, truth, hi)
        assert (e['bound'] == 'two_sided') == (hi is not None)
    if k_se == 8.0:
        assert all(res['axes'][ax]['bound'] == 'two_sided' for ax in WEIGHTED)


def test_run_length_independent_4_vs_12_s(tmp_path):
    """Slow envelope (tau 0.4 s): the after window is still on it, at the same place in both runs."""
    kw = dict(tau=0.4, truth_noise=0.002, topics={k: v for k, v in LEAN.items()
                                                  if 'applied' not in k})
    r4 = analyze(read_run(_bag(tmp_path, 'r4', duration=4.0, **kw)[0]))
    r12 = analyze(read_run(_bag(tmp_path, 'r12', duration=12.0, **kw)[0]))
    assert r4['windows']['after'] == pytest.approx(r12['windows']['after'])
    for ax in WEIGHTED:
        a4, a12 = r4['axes'][ax]['attenuation_db'], r12['axes'][ax]['attenuation_db']
        assert abs(a4 - a12) < 2.0
        assert a4 < 23.0   # still on the envelope (steady state would be 26 dB)


def test_short_run_names_what_is_missing(tmp_path):
    path, _ = _bag(tmp_path, 'short', duration=2.5)
    res = analyze(read_run(path))
    assert res['windows']['after'] is None
    assert res['axes']['p_dot']['attenuation_db'] is None
    msg = next(w for w in res['warnings'] if 'too short' in w)
    assert 'settle 1.000 s' in msg and 'missing' in msg and '2.834' in msg


def test_settle_tau_option(truth_bag):
    res = analyze(read_run(truth_bag[0]), settle_tau=5.0)
    tau = max(res['time_constant_s'][a] for a in WEIGHTED)
    assert tau == pytest.approx(0.1, rel=0.05)
    assert res['windows']['after'][0] == pytest.approx(1.0 + 5 * tau)
    assert 'tau' in res['windows']['settle_rule']


def test_cli_json_keys(truth_bag):
    out = subprocess.run([sys.executable, '-m', 'rsra_tools.cli', 'analyze', str(truth_bag[0]),
                          '--json', '--settle', '0.8'], capture_output=True, text=True,
                         env={**__import__('os').environ, 'PYTHONPATH': f'{SRC / "rsra_tools"}'
                              f':{SRC / "rsra_common"}'}, timeout=120)
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res['judged_on'] == 'truth'
    assert res['windows']['after'][0] == pytest.approx(1.8)
    assert {'floor_db', 'floor_limited', 'sensed'} <= set(res['axes']['q_dot'])
    assert 'segments_s' in res and 'controls' in res


# --------------------------------------------------------------------------
# independent check: difference the recorded true velocities (plain rosbags + numpy)

def test_independent_velocity_difference_agrees_with_truth(truth_bag):
    from velocity_check import velocity_attenuation_db
    res = analyze(read_run(truth_bag[0]))
    att = velocity_attenuation_db(truth_bag[0], res['windows'])
    for i, ax in enumerate(AXES):
        assert abs(att[i] - res['axes'][ax]['attenuation_db']) < 2.0, ax
    assert min(att[i] for i in (2, 3, 4)) > 20   # the weighted axes really are attenuated
