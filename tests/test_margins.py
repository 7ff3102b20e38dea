"""Margins of the loop a run flies (rsra_tools.stability): the disk margin against closed
forms (SISO first-order loop, MIMO one-way coupled loops), python-control's disk_margins on
the same loop, the bisection against a known threshold, a perturbation that changes the plant,
and the loop check that refuses a loop damped below loop_check.min_damping."""
import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
import yaml

from rsra_tools.stability.closed_loop import ClosedLoop
from rsra_tools.stability.margins import disk_margin, disk_to_gain_phase, loop_transfer_ss

REPO = Path(__file__).resolve().parents[1]
RATE = 500.0


def _loop(A_ol, B, C, rate=RATE) -> ClosedLoop:
    """A ClosedLoop whose plant-input break has the open loop (A_ol, B, C): u = C s, w -> s,
    closed by w = u (so L = -C (zI - A_ol)^-1 B)."""
    A = A_ol + B @ C
    ev = np.linalg.eigvals(A)
    ev = ev[np.argsort(-np.abs(ev))]
    return ClosedLoop(eigenvalues=ev, spectral_radius=float(np.abs(ev).max()),
                      s_plane=np.log(ev.astype(complex)) * rate, rate_hz=rate, delay_steps=0,
                      loop_delay_steps=0.0, mode="test", notes=[], matrix=A, input_matrix=B,
                      output_matrix=C, state_names=[f"x{i}" for i in range(len(A))])


def _first_order(k: float, a: float):
    """L(z) = k / (z - a) as (A_ol, B, C): S = (z - a) / (z - a + k)."""
    return np.array([[a]]), np.array([[1.0]]), np.array([[-k]])


def test_siso_disk_margin_of_a_first_order_loop_is_its_closed_form():
    """L = k/(z - a), k = -0.3, a = 0.5 (a discrete first-order lag, closed-loop pole 0.8):
    |S - 1/2| = |z - (a + k)| / (2 |z - (a - k)|) peaks at DC (z = 1): alpha = 2 |1 - a + k| /
    |1 - a - k| = 0.5; the disk gain margin is then the classical 1/|L(1)| = 5/3 (4.437 dB),
    the phase 2 atan(alpha/2) = 28.07 deg."""
    k, a = -0.3, 0.5
    cl = _loop(*_first_order(k, a))
    dm = disk_margin(cl)
    alpha = 2 * abs(1 - a + k) / abs(1 - a - k)
    for m in (dm["multiloop"], dm["multiloop_sigma"], dm["per_loop"][0]):
        assert m.alpha == pytest.approx(alpha, rel=1e-6)
        assert m.gain_db == pytest.approx(20 * math.log10(1 / abs(k / (1 - a))), rel=1e-5)
        assert m.phase_deg == pytest.approx(2 * math.degrees(math.atan(alpha / 2)), rel=1e-6)
    assert disk_to_gain_phase(alpha) == pytest.approx((20 * math.log10(5 / 3), 28.0725), rel=1e-4)


def test_a_lightly_damped_mode_sets_the_margin_however_narrow_its_peak():
    """A closed-loop pair at 26.6 rad/s with zeta 0.1 % (the width of |S| there is 0.03
    rad/s, a sixth of the log grid's spacing): the margin is the peak's, as a dense grid
    around the mode finds it."""
    w0, zeta, dt = 26.6, 0.001, 1.0 / RATE
    r, th = math.exp(-zeta * w0 * dt), w0 * math.sqrt(1 - zeta ** 2) * dt
    A = r * np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    B, C = np.array([[1.0], [0.0]]), np.array([[0.02, 0.0]])
    cl = _loop(A - B @ C, B, C)
    from rsra_tools.stability.margins import input_sensitivity
    wf = np.linspace(w0 - 1.0, w0 + 1.0, 200001)
    ref = 1.0 / np.max(np.abs(input_sensitivity(cl, wf)[:, 0, 0] - 0.5))
    assert ref < 0.2                                     # a thin margin, at the mode
    assert disk_margin(cl)["multiloop"].alpha == pytest.approx(ref, rel=1e-3)


def test_python_control_disk_margins_agree_on_the_same_discrete_loop():
    """control.disk_margins (python-control 0.10.2, SISO) on L as a discrete StateSpace gives
    the alpha of our own S evaluation, frequency by frequency."""
    import control
    cl = _loop(*_first_order(-0.3, 0.5))
    w = np.geomspace(0.05, 0.99 * math.pi * RATE, 200)
    DM, _, _ = control.disk_margins(loop_transfer_ss(cl), w, skew=0.0, returnall=True)
    ours = disk_margin(cl, w)["alpha_w"]
    np.testing.assert_allclose(ours, DM, rtol=1e-7)


def test_mimo_one_way_coupled_loops_have_the_weaker_loops_margin():
    """L upper triangular (loop 2 feeds loop 1, not back): every diagonal perturbation leaves
    the closed loop block triangular, so the multi-loop disk margin is exactly the weaker
    loop's own, min(alpha_1, alpha_2). The mu bound (AB13MD with D-scaling) finds it; the
    unstructured sigma_max bound is strictly more conservative with a strong coupling."""
    k1, a1, k2, a2 = -0.3, 0.5, -0.2, 0.6
    A_ol = np.diag([a1, a2])
    B = np.eye(2)
    C = np.array([[-k1, 3.0], [0.0, -k2]])           # L = -C (zI - A)^-1 B, upper triangular
    dm = disk_margin(_loop(A_ol, B, C))
    alphas = [2 * abs(1 - a + k) / abs(1 - a - k) for k, a in ((k1, a1), (k2, a2))]
    assert dm["multiloop"].alpha == pytest.approx(min(alphas), rel=2e-3)
    assert dm["multiloop_sigma"].alpha < 0.8 * min(alphas)
    for m, al in zip(dm["per_loop"], alphas):
        assert m.alpha == pytest.approx(al, rel=1e-6)


def test_bisection_finds_a_known_destabilising_change():
    """A figure that crosses zero at x = +5.3 and -2.2: the search returns the destabilising
    side within the tolerance; with the limit short of it, '> limit' (None)."""
    from rsra_tools.stability.search import search_direction
    f = lambda x: (5.3 - x) * (x + 2.2)                      # noqa: E731
    v, _, z, _ = search_direction(f, +1, 10.0, 0.01)
    assert 5.3 <= v <= 5.3 + 0.01 and z <= 0
    v, _, _, _ = search_direction(f, -1, 10.0, 0.01)
    assert -2.2 - 0.01 <= v <= -2.2
    v, reached, _, _ = search_direction(f, +1, 4.0, 0.01)
    assert v is None and reached == 4.0
    v, _, _, _ = search_direction(lambda x: 3.5 - x, +1, 25, 1, integer=True)
    assert v == 4.0


def test_a_perturbation_changes_the_plant_it_names():
    """Omega moves the plant's rotor speed; the lag damper, Lock number, density (with the
    Lock number: the blade is the same) and hub height change the blade-element parameters the
    plant is built from; the delays change the loop."""
    from rsra_sim.blade_element.params import load_blade_element_params
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.perturb import corners, perturbed_scenario
    sc = load_scenario("hover_blade_element")
    st0 = sc.simulator_settings

    def params(s):
        st = s.simulator_settings
        return load_blade_element_params(st.blade_element_file or None,
                                         model_omega=s.model.omega * st.omega_scale,
                                         overrides=st.blade_element_overrides)
    p0 = params(sc)
    p = params(perturbed_scenario(sc, {"omega": 2.0}))
    assert p.omega == pytest.approx(1.02 * p0.omega, rel=1e-12)
    p = params(perturbed_scenario(sc, {"lag_damper": -20.0, "hub_height": 0.5}))
    assert p.lag_damper == pytest.approx(0.8 * p0.lag_damper, rel=1e-12)
    assert p.hub[2] == pytest.approx(p0.hub[2] - 0.5, abs=1e-12)     # higher: z up (negative)
    p = params(perturbed_scenario(sc, {"air_density": -10.0}))
    assert p.rho == pytest.approx(0.9 * p0.rho) and p.I_beta == pytest.approx(p0.I_beta)
    p = params(perturbed_scenario(sc, {"lock_number": 10.0}))
    assert p.I_beta == pytest.approx(p0.I_beta / 1.1)
    s = perturbed_scenario(sc, {"accel_delay": 3, "command_delay": 2})
    assert s.simulator_settings.sensors.accelerometer.delay_steps == 3
    assert s.simulator_settings.actuation.pipeline_steps == 2
    assert sc.simulator_settings is st0                       # the original is untouched
    assert len(corners({"omega": 2, "lag_damper": 20, "weight": 5, "hub_height": 0.5})) == 24


def test_a_perturbation_moves_the_loop_roots():
    """Omega +5 % on the linear hover plant (kinematic rotor terms follow it): the loop the
    search judges is not the nominal one."""
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.perturb import perturbed_scenario
    from rsra_tools.stability.search import loop_on
    sc = load_scenario("hover")
    a, b = loop_on(sc), loop_on(perturbed_scenario(sc, {"omega": 5.0}))
    assert np.max(np.abs(np.sort_complex(a.eigenvalues) - np.sort_complex(b.eigenvalues))) > 1e-4


def test_an_unstable_nominal_loop_has_no_smallest_destabilising_change(tmp_path):
    """An 8-step accelerometer delay left uncompensated makes the linear hover loop unstable
    (README: spectral radius 1.007): the table says the nominal loop is already unstable in
    every row instead of bisecting down to its own tolerance."""
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.search import loop_on, perturbation_table
    d = yaml.safe_load((REPO / "config" / "scenarios" / "hover.yaml").read_text())
    d["simulator"] = {"sensors": {"accelerometer": {"delay_steps": 8}}}
    p = tmp_path / "hover_delay8.yaml"
    p.write_text(yaml.safe_dump(d))
    sc = load_scenario(str(p))
    assert not loop_on(sc).stable
    rows = perturbation_table(sc, ["omega", "command_delay"])
    assert len(rows) == 4
    for r in rows:
        assert r.value == 0.0 and "already unstable" in r.text(), r.text()
    # the nominal hover loop is stable: its Omega rows are real searches
    rows = perturbation_table(load_scenario("hover"), ["omega"])
    assert all("already unstable" not in r.text() and r.evaluations > 1 for r in rows)


def _low_margin_scenario(tmp_path, **check):
    d = yaml.safe_load((REPO / "config" / "scenarios" / "hover.yaml").read_text())
    d["loop_check"] = {"min_damping": 0.06, "warn_damping": 0.08, **check}
    d["duration_s"] = 0.4
    p = tmp_path / "hover_low_margin.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_run_refuses_a_loop_below_min_damping_naming_its_mode(tmp_path):
    """The hover loop's least damped mode is the 5/rev filter's (zeta 0.050 at 17.5 Hz):
    with loop_check.min_damping 0.06 `rsra run` refuses it (exit 2), naming the mode, its
    zeta and the threshold, before anything is written."""
    sc = _low_margin_scenario(tmp_path)
    p = subprocess.run(["rsra", "run", "--inproc", "--scenario", str(sc), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert "loop_check.min_damping 0.06" in p.stderr and "17.5" in p.stderr, p.stderr
    assert "zeta 0.050" in p.stderr, p.stderr
    assert not (tmp_path / "out").exists()


def test_allow_low_margin_runs_it_and_the_report_says_so_first(tmp_path):
    sc = _low_margin_scenario(tmp_path)
    out = tmp_path / "out"
    p = subprocess.run(["rsra", "run", "--inproc", "--scenario", str(sc), "--out", str(out),
                        "--allow-low-margin"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    first = (out / "report.md").read_text().splitlines()[0]
    assert first.startswith("**LOW MARGIN") and "zeta 0.050" in first, first
    run = json.loads((out / "run.json").read_text())
    assert next(iter(run)) == "warning" and run["loop_check"]["allowed_low_margin"] is True
    assert json.loads((out / "analysis.json").read_text())["loop_check"]["level"] == "low"
    # rsra compare behaves the same: refused without the flag, flagged with it
    c = subprocess.run(["rsra", "compare", str(out)], capture_output=True, text=True,
                       timeout=120)
    assert c.returncode == 2 and "loop_check.min_damping" in c.stderr, c.stdout + c.stderr
    c = subprocess.run(["rsra", "compare", str(out), "--allow-low-margin"],
                       capture_output=True, text=True, timeout=120)
    assert c.returncode == 0 and c.stdout.startswith("**LOW MARGIN"), c.stdout + c.stderr


def test_a_sweep_case_below_min_damping_is_a_refused_row(tmp_path):
    """rsra sweep checks each case as rsra run does: not run, status 'refused', the mode named;
    allowed, it runs and the row says low_margin."""
    from rsra_tools.studies.sweep import run_case
    d = yaml.safe_load(_low_margin_scenario(tmp_path).read_text())
    d["duration_s"] = 0.05
    case = {"hash": "low", "index": 0, "draw": 0, "params": {}, "scenario": d}
    row = run_case(case)
    assert row["status"] == "refused" and "17.5" in row["reason"], row
    row = run_case(case, allow_low_margin=True)
    assert row["status"] != "refused" and "LOW MARGIN" in row["low_margin"], row


def test_loop_check_settings_are_validated():
    from rsra_common.config import ConfigError
    from rsra_tools.runs.scenario import parse_loop_check
    assert parse_loop_check(None).min_damping == 0.02
    with pytest.raises(ConfigError, match="loop_check.min_damping"):
        parse_loop_check({"min_damping": -0.1})
    with pytest.raises(ConfigError, match="loop_check.warn_damping"):
        parse_loop_check({"min_damping": 0.05, "warn_damping": 0.01})
    with pytest.raises(ConfigError, match="loop_check"):
        parse_loop_check({"min_dampnig": 0.05})


def test_hhc_update_radius_on_a_scaled_plant_is_its_closed_form():
    """Unweighted, K = alpha (T'W T)^-1 T'W: on a plant T_p = c T the error map is
    (1 - alpha c) I, so the radius is |1 - alpha c| (c = 2, alpha = 0.5: 0; c = 0.5: 0.75)."""
    import dataclasses
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.hhc import update_radius
    s = dataclasses.replace(load_scenario("hover", controller_type="hhc").hhc_settings,
                            control_weight=0.0, rate_weight=0.0, alpha=0.5)
    rng = np.random.default_rng(1)
    n = len(s.channels)
    T = rng.normal(size=(2 * n, 2 * len(s.outputs)))
    for c in (2.0, 0.5, 3.0):
        assert update_radius(s, T, c * T) == pytest.approx(abs(1 - 0.5 * c), abs=1e-9)


def test_the_paper_gains_fly_on_calibration_b_but_miss_its_robust_goal():
    """Issue 27's headline on calibration (b) (fitted so that the paper's gains fly; the
    robust constraint has no solution inside the bounds, docs/notes/fit_plant.md): nominal,
    their least damping clears ``loop_check.min_damping`` (2 %) but not the 3 % goal (doc:
    2.62 %, the 5/rev filter mode); at the corner Omega +2 %, lag damper -20 %, weight +5 %,
    hub +0.5 ft the loop is unstable (doc: zeta -0.19 %, the lag mode near 29 rad/s).

    Mutations tried: the hub raised the wrong way (``perturb._blade_change`` z + value):
    fails (the corner is stable); the lag damper perturbation skipped (``keys`` emptied):
    fails (the corner is stable).
    """
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.margins import least_damped_mode
    from rsra_tools.stability.perturb import perturbed_scenario
    from rsra_tools.stability.search import loop_on
    sc = load_scenario("hover_blade_element_robust")
    nominal = least_damped_mode(loop_on(sc))
    assert nominal is not None and 0.02 <= nominal.zeta < 0.03, nominal
    corner = perturbed_scenario(sc, {"omega": 2.0, "lag_damper": -20.0, "weight": 5.0,
                                     "hub_height": 0.5})
    worst = least_damped_mode(loop_on(corner))
    assert worst is not None and worst.zeta < 0.0, worst
    assert 25.0 < abs(worst.s.imag) < 32.0, worst
