"""The judge sees a loop ringing at the lag mode, on real in-process runs of the blade-element plant.

The paper's gains with the lag damper cut (on calibration (b), where they fly) are unstable: the
progressing lag / cyclic-flap mode near 26.7 rad/s grows (the loop check that ``rsra run``
makes is bypassed by running in process). The analysis must flag the run and name the mode's
frequency, and measure the growth rate of the loop's own unstable root (the discrete closed
loop of :mod:`rsra_tools.stability.closed_loop`: theory, not the estimator), while the N/rev
windows still read tens of dB. The plant's own linearised gains on
the nominal plant (ζ ≈ 10 % on that mode) must not be flagged. 4-s runs (whole-run window
2-4 s); the runs are written to real MCAP bags and read back.
"""
import math

import numpy as np
import pytest

from rsra_common.config import load_yaml
from rsra_common.paths import config_dir
from rsra_tools.analysis import analyze
from rsra_tools.bag.read import read_run
from rsra_tools.stability.closed_loop import closed_loop
from rsra_tools.runs.inproc import run_inproc, write_bag
from rsra_tools.runs.scenario import load_scenario

LAG_MODE_HZ = 26.7 / (2 * math.pi)     # 4.25 Hz (issue 27)


def _scenario_file(tmp_path, name, **body):
    import yaml
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump({"description": name, "duration_s": 4.0, "seed": 0, **body}))
    return str(p)


def _judge(tmp_path, path):
    r = run_inproc(load_scenario(path))
    bag = tmp_path / "bag"
    write_bag(bag, r)
    return analyze(read_run(bag))


#: The plant on which the paper's gains fly (calibration (b), ζ 2.6 % nominal): a cut of its
#: lag damper makes the lag mode grow slowly, as a real aircraft's would, while the N/rev
#: windows still read tens of dB. (On the default calibration (a) the paper's gains are
#: unstable by +2.2 1/s and the N/rev windows see it too.)
PLANT_FILE = "blade_element_robust.yaml"


def _unstable_lag_case(tmp_path):
    """The paper's gains with the lag damper of :data:`PLANT_FILE` cut until the loop check's
    discrete closed loop has the lag mode unstable, growing at 0.1-1.5 1/s: the scenario
    file and that root [1/s]."""
    damper = load_yaml(config_dir() / PLANT_FILE)["rotor"]["lag"]["damper_ft_lb_s_rad"]
    for factor in (0.8, 0.7, 0.6, 0.5, 0.4):
        path = _scenario_file(tmp_path, f"lag_damper_x{factor:g}", simulator={
            "plant": "blade_element",
            "blade_element": {"file": PLANT_FILE, "overrides": {"rotor": {"lag": {
                "damper_ft_lb_s_rad": factor * damper}}}}})
        s = closed_loop(load_scenario(path)).s_plane
        lag = s[(abs(s.imag) > 20) & (abs(s.imag) < 35)]
        if len(lag) and 0.1 < lag.real.max() < 1.5:
            return path, lag[np.argmax(lag.real)]
    pytest.fail("no lag-damper cut down to 40 % makes the paper's gains' lag mode grow "
                "at 0.1-1.5 1/s")


def test_a_loop_growing_at_the_lag_mode_is_flagged_at_the_loops_own_root(tmp_path):
    path, root = _unstable_lag_case(tmp_path)
    res = _judge(tmp_path, path)
    oh = res["axes"]["p_dot"]["off_harmonic"]
    print(f"root {root:.3f}: line", {k: oh[k] for k in ("freq_hz", "growth_per_s",
                                                        "growth_ci95", "cause")})
    assert "p_dot" in res["off_harmonic_flagged"] and oh["flagged"] and oh["grows"]
    # the line is the loop's own unstable root: its frequency and growth rate
    # (a 2-s window of a nonlinear plant: within 0.1 Hz, a fifth of its 1/T bin)
    assert oh["freq_hz"] == pytest.approx(abs(root.imag) / (2 * math.pi), abs=0.1)
    assert oh["growth_ci95"][0] > 0
    assert oh["growth_per_s"] == pytest.approx(root.real, abs=0.1 + 0.2 * root.real)
    assert f"{oh['freq_hz']:.2f} Hz" in oh["cause"]
    # the N/rev windows still read tens of dB: only the new judge sees it
    assert res["axes"]["p_dot"]["attenuation_db"] > 30


def test_the_plants_own_gains_on_the_nominal_plant_are_not_flagged(tmp_path):
    res = _judge(tmp_path, "hover_blade_element_linearised_gains")
    print({ax: e["off_harmonic"] for ax, e in res["axes"].items()})
    assert res["off_harmonic_flagged"] == []
