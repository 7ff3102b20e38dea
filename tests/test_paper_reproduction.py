"""Headline figures of docs/paper-reproduction.md kept within stated bands (issue 12).

The plant is the calibrated one (issue 19, docs/notes/fit_plant.md). One hover trim shared by
the module. Experiment 2 (the plant's own model gives the paper's attenuation) flies the doc's
full 4-s scenario with the doc's windows and must reproduce the doc's figures within 3 dB
(:data:`EXPECTED`): a ">= X" figure by its 95 % lower bound, a point figure by its estimate.
The other experiments are fast versions (2.4 s runs in process, switch-on at 1 s, windows of
0.6 s, truth channel, realistic sensors) with bands that show a sign change or a lost 20 dB.
The airspeed sweep is ``slow``.
"""
from __future__ import annotations

import math

import pytest

from rsra_tools.analysis import analyze
from rsra_tools.runs.inproc import run_inproc
from rsra_tools.bag.memory import run_data
from rsra_tools.runs.scenario import load_scenario


#: The doc's headline figures (docs/paper-reproduction.md, section 3 and 4) [dB], in ONE
#: place: the blade-element plant is being recalibrated; after a change, rerun the doc's
#: commands, update the doc and this table together (never widen TOLERANCE_DB to pass).
#: ("bound", X): the doc prints "≥ X"; ("point", X): the doc prints X.
EXPECTED = {
    # rsra run --scenario hover_blade_element_linearised_gains --inproc (calibration (a),
    # issue 27: docs/notes/fit_plant.md)
    "exp2_linearisation_gains": {"p_dot": ("point", 36.3), "q_dot": ("point", 41.6),
                                 "w_dot": ("point", 51.0)},
    # rsra run --scenario forward_120kt_linearised_gains --inproc (calibration (a))
    "exp4_120kt_own_gains": {"p_dot": ("point", 32.2), "q_dot": ("point", 38.9),
                             "w_dot": ("point", 44.1)},
    # rsra airspeed-sweep --speeds 0:140:20 --scenario forward_120kt_linearised_gains
    # (section 5, calibration (a)): the rows at 0, 60 and 120 kt
    "exp5_own_gains_0kt": {"w_dot": ("point", 51.0), "p_dot": ("point", 36.3),
                           "q_dot": ("point", 41.6)},
    "exp5_own_gains_60kt": {"w_dot": ("point", 48.3), "p_dot": ("point", 36.2),
                            "q_dot": ("point", 47.7)},
    "exp5_own_gains_120kt": {"w_dot": ("point", 44.0), "p_dot": ("point", 32.2),
                             "q_dot": ("point", 39.1)},
}
TOLERANCE_DB = 3.0


def _check_expected(res, key):
    for ax, (kind, x) in EXPECTED[key].items():
        e = res["axes"][ax]
        lo = e["attenuation_ci95_db"][0]
        print(f"{key} {ax}: {e['attenuation_db']:.1f} dB (95 % from {lo:.1f}, {e['bound']}); "
              f"doc {'>= ' if kind == 'bound' else ''}{x}")
        if kind == "bound" or e["bound"] == "lower_95":
            assert lo >= x - TOLERANCE_DB, (ax, lo, x)
        else:
            assert abs(e["attenuation_db"] - x) <= TOLERANCE_DB, (ax, e["attenuation_db"], x)


@pytest.fixture(scope="module")
def hover_trim():
    from rsra_sim.linearise import blade_element_plant
    _, tr = blade_element_plant(0.0)
    return tr


def _fly(name, trim, duration=2.4, before=0.6, settle=0.6, after=0.6):
    from rsra_sim.simulation import make_plant
    sc = load_scenario(name, duration_s=duration)
    plant = make_plant(sc.model, sc.simulator_settings, trim_result=trim)
    r = run_inproc(sc, plant=plant)
    assert not r.diverged, r.diverged
    res = analyze(run_data(r), before_s=before, settle_s=settle, after_s=after)
    assert res["judged_on"] == "truth"
    return res


def _att(res, ax):
    return res["axes"][ax]["attenuation_db"]


def test_exp1_paper_gains_attenuate_on_calibration_b_chosen_so_that_they_fly():
    """Experiment 1 on calibration (b) (config/blade_element_robust.yaml, issue 27): a plant
    fitted to F, G AND to the paper's gains flying, so this is consistency, not evidence:
    >= 20 dB on p_dot, q_dot, w_dot (doc: 4 s in process, 47.7 / 39.9 / 40.3 dB), inside the
    2-deg authority."""
    res = _fly("hover_blade_element_robust", None)
    for ax in ("p_dot", "q_dot", "w_dot"):
        assert _att(res, ax) > 20.0, ax
    for c in ("A1s", "B1s"):
        assert res["controls"][c]["n_rev_after_deg"] < 1.0


def test_exp1_the_run_check_builds_the_blade_element_loop():
    """`rsra run`'s closed-loop check on the blade-element plants (not skipped): on the default,
    calibration (a) (F, G only), the paper's gains are a failed prediction, unstable on the
    progressing lag mode (s = +2.19 +/- 28.1j); on calibration (b) stable; with filter-state
    feedback only unstable (its growing root near 26-29 rad/s)."""
    from rsra_tools.stability.closed_loop import closed_loop
    full = closed_loop(load_scenario("hover_blade_element"))
    assert not full.stable and any("blade-element" in n for n in full.notes)
    s = [z for z in full.s_plane if z.real > 0]
    assert s and all(1.5 < z.real < 3.0 and 27.0 < abs(z.imag) < 29.5 for z in s), s
    assert closed_loop(load_scenario("hover_blade_element_robust")).stable
    fo = closed_loop(load_scenario("hover_blade_element_filter_only"))
    assert not fo.stable
    s = [z for z in fo.s_plane if z.real > 0]
    assert s and all(20.0 < abs(z.imag) < 32.0 for z in s), s


def test_exp2_linearisation_gains_attenuate_the_three_channels(hover_trim):
    """Experiment 2a: designed on the plant's own hover linearisation (rsra linearise), the
    controller removes p_dot, q_dot, w_dot: the doc's 4-s run and windows, its figures within
    3 dB (:data:`EXPECTED`)."""
    from rsra_sim.simulation import make_plant
    sc = load_scenario("hover_blade_element_linearised_gains")
    r = run_inproc(sc, plant=make_plant(sc.model, sc.simulator_settings, trim_result=hover_trim))
    assert not r.diverged, r.diverged
    res = analyze(run_data(r))
    assert res["judged_on"] == "truth"
    _check_expected(res, "exp2_linearisation_gains")


@pytest.mark.xfail(strict=True, reason="issue 27: on calibration (a) the identified-model gains "
                   "give p_dot 17.9 dB in this 2.4-s run (settle 0.6 s); the doc's 4-s run gives "
                   "44.1 / 30.9 / 31.3 dB (docs/notes/fit_plant.md): the claim is open")
def test_exp2_identified_model_gains_attenuate_the_three_channels(hover_trim):
    """Experiment 2b: designed on the model identified from an excited blade-element run."""
    res = _fly("hover_blade_element_identified_gains", hover_trim)
    for ax in ("p_dot", "q_dot", "w_dot"):
        assert _att(res, ax) > 20.0, ax


def test_exp3_filter_only_on_paper_gains_goes_unstable(hover_trim):
    """Experiment 3: rotor-state gains zeroed (forced past the run check, in process): the
    rotor's cyclic flapping grows after switch-on (doc: 0.04 -> 3.5 deg within 1.5 s, then
    the 2-deg authority limit), the paper's "rapidly went unstable"."""
    import numpy as np
    from rsra_sim.simulation import make_plant
    sc = load_scenario("hover_blade_element_filter_only", duration_s=3.0)
    r = run_inproc(sc, plant=make_plant(sc.model, sc.simulator_settings, trim_result=hover_trim))
    t = np.arange(r.steps) * r.period_ns * 1e-9
    b = np.abs(r.mbc[:, 1:3]).max(axis=1)
    before = b[(t > 0.5) & (t < 1.0)].max()
    late = b[(t > 2.5) & (t < 3.0)].max()
    assert late > 10.0 * before, (before, late)
    # it grows at the frequency of the loop check's unstable root (doc: 26.0 rad/s predicted,
    # 26.7 rad/s in the run): zero crossings of beta_1s while it grows (1.8-2.6 s)
    from rsra_tools.stability.closed_loop import closed_loop
    root = max(closed_loop(sc).s_plane, key=lambda z: z.real)
    sel = (t > 1.8) & (t < 2.6)
    x = r.mbc[sel, 2] - r.mbc[sel, 2].mean()
    n = np.count_nonzero(np.sign(x[1:]) != np.sign(x[:-1]))
    w = np.pi * n / (t[sel][-1] - t[sel][0])
    assert w == pytest.approx(abs(root.imag), rel=0.1), (w, root)


def test_exp3_filter_only_instability_lives_in_the_lag_states():
    """Filter-only roots: unstable on the plant's full linearisation (lag kept; the run
    check), stable once the lag states are truncated (the 14-state `rsra linearise` model)
    and on the paper's F, G; the plant's own linearisation gains are stable on it."""
    from rsra_common.paths import config_path
    from rsra_tools.stability.closed_loop import closed_loop
    from rsra_tools.stability.loop_roots import roots_on_plant
    lin = str(config_path("blade_element_hover_linearised.yaml"))
    assert not closed_loop(load_scenario("hover_blade_element_filter_only")).stable
    assert roots_on_plant("hover_blade_element_filter_only", lin).stable
    assert roots_on_plant("hover_blade_element_filter_only").stable     # paper F, G plant
    assert roots_on_plant("hover_blade_element_linearised_gains", lin).stable


def test_exp4_hover_controller_at_120_kt():
    """Experiment 4: the plant's own hover controller (linearisation gains) flown unchanged at
    120 kt (Fig. 11): the doc's 4-s run and windows, its figures within 3 dB (:data:`EXPECTED`)."""
    from rsra_sim.linearise import blade_element_plant
    from rsra_sim.simulation import make_plant
    _, tr = blade_element_plant(120.0)
    sc = load_scenario("forward_120kt_linearised_gains")
    r = run_inproc(sc, plant=make_plant(sc.model, sc.simulator_settings, trim_result=tr))
    assert not r.diverged, r.diverged
    res = analyze(run_data(r))
    assert res["judged_on"] == "truth"
    _check_expected(res, "exp4_120kt_own_gains")


@pytest.mark.slow
def test_exp5_attenuation_against_airspeed_stays_positive_to_120_kt():
    """Experiment 5: the plant's own hover gains through the airspeed sweep (continued trims)
    keep the doc's 0, 60 and 120-kt figures within 3 dB on w_dot, p_dot and q_dot, judged by
    the statistic the sweep prints (:data:`EXPECTED`)."""
    from rsra_tools.studies.airspeed_sweep import sweep_airspeed
    rows = sweep_airspeed([0.0, 60.0, 120.0], "forward_120kt_linearised_gains", 4.0)
    for r in rows:
        assert r["ok"], r["error"]
        assert r["judged_on"] == "truth"
        _check_expected(r, f"exp5_own_gains_{r['speed_kt']:.0f}kt")
    assert not math.isnan(rows[-1]["axes"]["w_dot"]["n_rev_before"])
