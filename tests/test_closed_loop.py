"""Discrete closed loop of what runs (plant + SAS + controller at the step rate, the
accelerometer's averaging and delay): against the continuous closed loop (exp(lambda dt)),
phase compensation against its closed form, and the start-up refusal of an unstable loop."""
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from rsra_sim.sas import sas_closed_loop_eigenvalues
from rsra_tools.stability.closed_loop import closed_loop
from rsra_tools.runs.scenario import load_scenario
from vibration_controller.control_law import phase_compensate
from vibration_controller.design import design_from_file
from vibration_controller.gains import Gains

REPO = Path(__file__).resolve().parents[1]


def test_sas_only_roots_are_the_continuous_roots_mapped_by_exp():
    sc = load_scenario("hover_open_loop")
    cl = closed_loop(sc)
    cont = sas_closed_loop_eigenvalues(sc.model, sc.simulator_settings.sas)
    slow = cont[np.abs(cont) < 5.0]                 # fuselage roots, well below Nyquist
    disc = cl.s_plane[np.isfinite(cl.s_plane)]
    for lam in slow:
        # half a step of ZOH and of averaging shift roots by O(lambda dt): 2 % of |lambda|
        assert np.min(np.abs(disc - lam)) < 0.02 * abs(lam) + 1e-3, lam
    assert cl.stable


def test_phase_compensation_rotates_each_filter_pair_by_w_tau():
    gains = Gains.from_design(design_from_file(REPO / "config" / "rsra_hover_model.yaml"))
    tau = 0.006
    Kc = phase_compensate(gains.K, gains, tau)
    n0 = gains.n_model_states
    np.testing.assert_array_equal(Kc[:, :n0], gains.K[:, :n0])     # rotor/fuselage untouched
    for i, f in enumerate(gains.filters):
        w = f.omega_rad_s
        c = gains.K[:, n0 + 2 * i] + 1j * w * gains.K[:, n0 + 2 * i + 1]
        cc = Kc[:, n0 + 2 * i] + 1j * w * Kc[:, n0 + 2 * i + 1]
        np.testing.assert_allclose(np.abs(cc), np.abs(c), rtol=1e-12)
        np.testing.assert_allclose(np.angle(cc / c), w * tau, atol=1e-12)


def _scenario_file(tmp_path, delay, comp):
    d = yaml.safe_load((REPO / "config" / "scenarios" / "hover.yaml").read_text())
    d["simulator"] = {"sensors": {"accelerometer": {"delay_steps": delay}}}
    d["controller"] = {"loop_delay_steps": comp}
    p = tmp_path / f"delay{delay}_comp{comp}.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_compensation_keeps_a_long_delay_stable(tmp_path):
    bad = closed_loop(load_scenario(str(_scenario_file(tmp_path, 8, 1.0))))
    good = closed_loop(load_scenario(str(_scenario_file(tmp_path, 8, 9.0))))
    assert not bad.stable and good.stable


def test_run_refuses_an_unstable_loop_naming_the_fix(tmp_path):
    sc = _scenario_file(tmp_path, 8, 1.0)
    p = subprocess.run(["rsra", "run", "--inproc", "--scenario", str(sc), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "unstable" in p.stderr and "loop_delay_steps" in p.stderr
    assert not (tmp_path / "out").exists()              # refused before anything was written


def test_a_slow_airframe_mode_of_the_sas_only_loop_runs_with_a_warning(capsys):
    """At 120 kt the SAS-only airframe has a slow unstable mode; the vibration controller adds
    no unstable root, so `rsra run` goes ahead and names the mode. A loop the controller makes
    unstable (filter-state feedback only on the blade-element plant) is still refused."""
    from rsra_common.config import ConfigError
    from rsra_tools.commands.run import _check_closed_loop
    from rsra_tools.stability.closed_loop import closed_loop
    from rsra_tools.runs.scenario import load_scenario
    sc = load_scenario("forward_120kt_linearised_gains")
    loop, _ = _check_closed_loop(sc)
    assert loop is not None and not loop.stable
    err = capsys.readouterr().err
    assert "slow unstable mode" in err and "doubling time" in err, err
    base = closed_loop(__import__("dataclasses").replace(sc, vibration_controller=False))
    assert not base.stable          # the airframe's own mode, with the SAS alone
    with pytest.raises(ConfigError, match="unstable"):
        _check_closed_loop(load_scenario("hover_blade_element_filter_only"))
