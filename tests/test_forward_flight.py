"""Issue 12 on the blade-element plant: trim in forward flight, linearisation, the N/rev
response of the linearisation against the nonlinear plant, the airspeed sweep's handling of a
failed trim. Independent references: the in-vacuo flapping equations in MBC (closed form),
the nonlinear plant itself for the linearisation (a different computation: time simulation
and harmonic fit against Jacobians on the trim orbit)."""
from __future__ import annotations

import numpy as np
import pytest

from rsra_common.model import load_model
from rsra_common.paths import config_path


def _vacuum_kernel():
    from rsra_sim.blade_element import kernel as K
    from rsra_sim.blade_element import packing as PK
    from rsra_sim.blade_element.params import load_blade_element_params
    p = load_blade_element_params(None, overrides={"rotor": {"lag": {"enabled": False}}})
    P, seg, harm = K.pack(p, mode=K.MODE_FROZEN)
    # (almost) no air, no gravity, no vibration source: the blades' inertial terms alone
    P[PK._RHO] = 1e-12
    P[PK._G] = 0.0
    P[PK._HS] = 0.0
    N = p.n_blades
    ny = K.n_state(N, False)
    W, aux, bdd = np.zeros(K.scratch_size(N)), np.zeros(K.NAUX), np.zeros(1)

    def f(y, u, t):
        dy = np.zeros(ny)
        K.derivative(t, y, u, P, seg, harm, bdd, dy, aux, W)
        return dy
    return p, f, ny


def test_flap_rows_carry_the_gyroscopic_2_omega_terms_exactly():
    """Kernel + MBC linearisation in vacuo, fuselage held: the MBC flap rows are the closed-form
    flapping equations beta_hc'' = -(nu^2 - h^2) Omega^2 beta_hc - 2 h Omega beta_hs' (and
    +2 h Omega beta_hc' in the sine row), with nu^2 = 1 + e S_beta / I_beta (offset hinge)."""
    from rsra_sim.linearise import RotorLayout, periodic_linearisation
    p, f, ny = _vacuum_kernel()
    N = p.n_blades
    lay = RotorLayout(N, tuple(range(9, 9 + N)), tuple(range(9 + N, 9 + 2 * N)))
    y0 = np.zeros(ny)
    y0[9 + 2 * N] = 0.05          # a small inflow (keeps the inflow equations regular)
    lin = periodic_linearisation(f, lambda t: y0, np.zeros(4), p.omega, lay, 0.0, 20)
    a, r = list(lay.flap_index), list(lay.rate_index)
    A = lin.A[np.ix_(r, a + r)]   # rows: beta_0'', beta_1c'', beta_1s'', beta_2c'', beta_2s''
    Om = p.omega
    nu2 = 1.0 + p.hinge_offset * p.radius * p.S_beta / p.I_beta
    ref = np.zeros((N, 2 * N))
    ref[0, 0] = -nu2 * Om ** 2
    for h in (1, 2):
        c, s = 2 * h - 1, 2 * h
        ref[c, c] = ref[s, s] = -(nu2 - h * h) * Om ** 2
        ref[c, N + s] = -2 * h * Om
        ref[s, N + c] = 2 * h * Om
    np.testing.assert_allclose(A, ref, atol=1e-6 * Om ** 2)
    assert A[1, N + 2] == pytest.approx(-2 * Om, rel=1e-9)
    assert A[2, N + 1] == pytest.approx(2 * Om, rel=1e-9)


def test_trim_at_120_kt_is_nose_down_with_forward_cyclic():
    from rsra_sim.linearise import blade_element_plant
    _, tr = blade_element_plant(120.0)
    assert tr.residual_normalised < 1e-6
    assert np.degrees(tr.theta) < -1.0              # nose down (calibrated plant: -1.8 deg)
    assert np.degrees(tr.controls[0]) > 4.0         # B1s forward cyclic (hover: +0.1 deg)
    assert tr.body_velocity[0] == pytest.approx(120 * 1.6878098571 * np.cos(tr.theta), rel=1e-9)


@pytest.mark.slow
def test_trim_converges_at_0_60_120_kt():
    from rsra_sim.linearise import blade_element_plant
    prev = None
    for v in (0.0, 60.0, 120.0):
        _, tr = blade_element_plant(v, initial=prev)
        assert tr.residual_normalised < 1e-6, v
        prev = tr


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "the doc's 5 % does not hold on the calibrated plant even with rigid lag: p_dot/theta_C "
    "11.9 %, q_dot/B1s 7.2 % (all within 5 % on the plant of issue 12); the bound is kept, "
    "not widened"))
def test_linearised_hover_model_matches_the_nonlinear_plant_at_n_per_rev():
    """rsra linearise's 14-state hover model against the blade-element plant with the
    rigid-lag option (the 14 states then hold the rotor; with the lag hinge the truncated lag
    states matter and the full linearisation is the model: rsra fit-plant, the loop check):
    the same small N/rev swashplate inputs, SAS on, through the same simulator loop; <= 5 % in
    every dominant input-output pair (|H| >= 20 % of that output's largest)."""
    rigid = {"rotor": {"lag": {"enabled": False}}}
    from rsra_sim.linearise import linearise_blade_element
    from rsra_common.model import RotorcraftModel
    from rsra_tools.studies.nrev_response import (OUTPUTS, blade_settings, linear_settings,
                                          nrev_response)
    F, G, info = linearise_blade_element(0.0, 60, overrides=rigid)
    tm, _ = load_model(config_path("rsra_hover_model.yaml"))
    lin = RotorcraftModel(name="lin", F=F, G=G, state_names=tm.state_names,
                          control_names=tm.control_names, state_units=tm.state_units,
                          control_units=tm.control_units, n_blades=tm.n_blades,
                          omega=info["plant"].omega, description="")
    Hl = nrev_response(lin, linear_settings())
    Hb = nrev_response(lin, blade_settings(rigid))    # vibration source off, trimmed again
    checked = 0
    for i, (name, _, _) in enumerate(OUTPUTS):
        big = np.abs(Hb[i]) >= 0.2 * np.abs(Hb[i]).max()
        for j in np.flatnonzero(big):
            err = abs(Hl[i, j] - Hb[i, j]) / abs(Hb[i, j])
            # measured on the calibrated plant (rigid-lag option): p_dot/theta_C 11.9 %, q_dot/B1s
            # 7.2 %, the others <= 5.3 % (all <= 5 % on the plant of issue 12); the truncated
            # beta_2c, beta_2s and inflow states carry the rest (residualising the inflow: 31 %)
            assert err <= 0.05, (name, j, err)
            checked += 1
    assert checked >= 8


#: The linearisation's headline (docs/paper-reproduction.md: "every dominant pair is within
#: 5 %"), in one place: update with the doc after a recalibration of the plant.
LINEARISATION_EXPECTED = {"dominant_pair_error": 0.05, "dominant_fraction": 0.2,
                          "pairs_at_least": 8}


@pytest.mark.xfail(strict=True, reason=(
    "the calibrated plant has lag hinges and dampers: the 14-state model file keeps no lag "
    "or inflow states, and its 5/rev response misses the lag-damped plant's (q_dot/B1s off "
    "by 71 %); it held within 5 % on the rigid-lag plant. The full-order linearisation is "
    "what the closed-loop check and rsra fit-plant use (docs/notes/fit_plant.md)"))
def test_shipped_linearisation_matches_the_nonlinear_plant_at_n_per_rev():
    """The fast form of the claim, in CI: config/blade_element_hover_linearised.yaml (what
    `rsra linearise` wrote) against the blade-element plant at N/rev, same inputs, SAS on."""
    from rsra_tools.studies.nrev_response import (OUTPUTS, blade_settings, linear_settings,
                                                  nrev_response)
    lin, _ = load_model(config_path("blade_element_hover_linearised.yaml"))
    Hl = nrev_response(lin, linear_settings())
    Hb = nrev_response(lin, blade_settings())
    x = LINEARISATION_EXPECTED
    worst, checked = 0.0, 0
    for i, (name, _, _) in enumerate(OUTPUTS):
        big = np.abs(Hb[i]) >= x["dominant_fraction"] * np.abs(Hb[i]).max()
        for j in np.flatnonzero(big):
            err = abs(Hl[i, j] - Hb[i, j]) / abs(Hb[i, j])
            worst = max(worst, err)
            assert err <= x["dominant_pair_error"], (name, j, err)
            checked += 1
    print(f"{checked} dominant pairs, worst complex error {worst:.1%}")
    assert checked >= x["pairs_at_least"]


def test_airspeed_sweep_reports_a_failed_trim_and_goes_on():
    from rsra_tools.studies.airspeed_sweep import parse_speeds, sweep_airspeed
    assert parse_speeds("0:140:10")[-1] == 140.0 and len(parse_speeds("0:140:10")) == 15
    rows = sweep_airspeed([0.0, 10.0], overrides={"trim": {"max_iterations": 1}})
    assert [r["ok"] for r in rows] == [False, False]
    for r in rows:
        assert r["error"].startswith("trim failed") and "did not converge" in r["error"]


def test_airspeed_sweep_names_a_speed_that_rsra_run_would_refuse():
    """At 120 kt the sweep's loop check on its own trim gives `rsra run`'s verdicts (refused:
    `forward_120kt`; warns and runs: `forward_120kt_linearised_gains`, asserted on a cold trim
    in test_closed_loop.py): the paper's hover gains destabilise the slow airframe mode, the
    plant's own hover gains leave it as the SAS-only airframe has it."""
    from rsra_sim.linearise import blade_element_plant
    from rsra_sim.simulation import make_plant
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.studies.airspeed_sweep import loop_check
    _, tr = blade_element_plant(120.0)
    verdicts = {}
    for name in ("forward_120kt", "forward_120kt_linearised_gains"):
        sc = load_scenario(name)
        verdicts[name] = loop_check(sc, make_plant(sc.model, sc.simulator_settings,
                                                   trim_result=tr))
    paper, own = verdicts["forward_120kt"], verdicts["forward_120kt_linearised_gains"]
    assert paper["verdict"] == "REFUSED", paper
    assert own["verdict"] == "airframe mode, runs", own
    assert paper["unstable_sas_only"] and own["unstable_sas_only"]   # the airframe's own mode
    # the paper's gains make it faster than the SAS-only airframe's by more than the tolerance
    assert max(r for r, _ in paper["unstable"]) > max(r for r, _ in paper["unstable_sas_only"]) + 0.02


def test_airspeed_sweep_trims_the_base_scenarios_own_calibration():
    """A base scenario on calibration (b) (``blade_element.file: blade_element_robust.yaml``)
    is trimmed on (b): hover pitch +1.51 deg, against +2.87 deg on the default (a)
    (docs/notes/fit_plant.md, the calibrations' table), and flown on the plant it trimmed.

    Mutation tried: the trim without the scenario's file (``blade_element_plant(v,
    overrides=...)``, the earlier code): fails (theta 2.87 deg, the default plant's).
    """
    from rsra_tools.studies.airspeed_sweep import sweep_airspeed
    lines: list = []
    rows = sweep_airspeed([0.0], base_scenario="hover_blade_element_robust", duration_s=1.2,
                          log=lines.append)
    assert rows[0]["trim"]["theta_deg"] == pytest.approx(1.51, abs=0.03), rows[0]["trim"]
    assert lines and lines[0].startswith("   0.0 kt: theta +1.5"), lines
