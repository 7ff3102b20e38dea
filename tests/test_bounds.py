"""The bench's confidence intervals cover what they say (Monte Carlo through harmonic_fit).

Every window is a real 1-s analysis window at 500 Hz with the 5/rev line of the hover rotor,
fitted by :func:`rsra_tools.analysis.harmonics.harmonic_fit` with its PSD-based standard
errors; 2000 seeded windows per case, all fitted in one vectorised solve. Nominal 95 % must
cover 93-97 % of the windows at every SNR from 0 to 10 se, for white and for coloured
(AR(1), pole 0.9) noise; the attenuation's interval (both windows uncertain) likewise.
"""
import math

import numpy as np
import pytest
from scipy.signal import lfilter

from rsra_tools.analysis.bounds import amplitude_interval, attenuation_interval, rice_cdf
from rsra_tools.analysis.harmonics import harmonic_fit

FS, W, M = 500.0, 110.75, 2000
T = np.arange(500) / FS
SNRS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0)


def _noise(rng, kind):
    e = rng.normal(size=(T.size + 300, M))
    if kind == "coloured":
        e = lfilter([1.0], [1.0, -0.9], e, axis=0)
    return e[300:]


def _true_se(kind):
    """The se of a fitted quadrature component, from 2000 pure-noise windows."""
    f = harmonic_fit(T, _noise(np.random.default_rng(99), kind), W, (1, 2))
    return math.sqrt(np.mean(np.abs(f.coef[0]) ** 2) / 2.0)


def _windows(rng, kind, amplitude):
    y = amplitude * np.cos(W * T[:, None] + rng.uniform(0, 2 * np.pi, M)) + _noise(rng, kind)
    f = harmonic_fit(T, y, W, (1, 2))
    return f.amplitude[0], f.amplitude_se[0]


def test_rice_cdf_is_the_distribution_of_a_noisy_amplitude():
    rng = np.random.default_rng(1)
    for nu in (0.0, 1.0, 3.0):
        r = np.abs(nu + rng.normal(size=20000) + 1j * rng.normal(size=20000))
        for q in (0.5, 1.5, 3.0):
            assert rice_cdf(q, nu, 1.0) == pytest.approx(np.mean(r <= q), abs=0.01)


@pytest.mark.parametrize("kind", ["white", "coloured"])
def test_amplitude_interval_covers_95_percent_at_every_snr(kind):
    rng = np.random.default_rng(7)
    se = _true_se(kind)
    cover = {}
    for snr in SNRS:
        r, s = _windows(rng, kind, snr * se)
        lo, hi = amplitude_interval(r, s)
        cover[snr] = float(np.mean((lo <= snr * se) & (snr * se <= hi)))
    print(kind, {k: round(v, 3) for k, v in cover.items()})
    assert all(0.93 <= c <= 0.97 for c in cover.values()), cover


@pytest.mark.parametrize("kind", ["white", "coloured"])
def test_attenuation_interval_covers_95_percent_with_both_windows_uncertain(kind):
    rng = np.random.default_rng(8)
    se = _true_se(kind)
    before = 20.0 * se                                   # a before window 20 se up
    rb, sb = _windows(rng, kind, before)
    cover, one_sided = {}, {}
    for snr in SNRS[1:]:
        ra, sa = _windows(rng, kind, snr * se)
        att_true = 20 * math.log10(before / (snr * se))
        _, lo, hi, bound = attenuation_interval(rb, sb, ra, sa)
        hi = np.where(np.isnan(hi), np.inf, hi)
        cover[snr] = float(np.mean((lo <= att_true) & (att_true <= hi)))
        one_sided[snr] = float(np.mean(bound == "lower_95"))
    print(kind, "cover", {k: round(v, 3) for k, v in cover.items()},
          "one-sided", {k: round(v, 2) for k, v in one_sided.items()})
    assert all(0.93 <= c <= 0.97 for c in cover.values()), cover
    assert one_sided[0.5] > 0.8 and one_sided[10.0] == 0.0


def test_the_old_three_se_floor_was_not_a_bound():
    """The rule this replaces: 20 log10(before / 3 se) when after < 3 se. At a true residual
    of 3.5 se it printed a floor above the true attenuation in about a fifth of the windows;
    the 95 % lower bound errs in at most 5 %."""
    rng = np.random.default_rng(3)
    se = _true_se("white")
    before, after = 1000.0 * se, 3.5 * se
    rb, sb = _windows(rng, "white", before)
    ra, sa = _windows(rng, "white", after)
    att_true = 20 * math.log10(before / after)
    floor = 20 * np.log10(rb / (3 * sa))
    old_wrong = np.mean((ra < 3 * sa) & (floor > att_true))
    _, lo, _, _ = attenuation_interval(rb, sb, ra, sa)
    assert old_wrong > 0.1
    assert np.mean(lo > att_true) <= 0.05


def test_tables_print_the_bound_where_it_is_the_bound():
    """A one-sided case prints "≥ lo" in rsra compare / sweep rows, and the worst case of a
    set is judged on the figure each case can claim (its lower bound when one-sided)."""
    from rsra_tools.studies.judge import attenuation_cell
    from rsra_tools.studies.sweep_plots import worst_case
    one = {"att_db.p_dot": 55.0, "att_ci95_lo_db.p_dot": 41.2, "att_ci95_hi_db.p_dot": None,
           "att_bound.p_dot": "lower_95", "case": "a", "controller": "fs_lqr"}
    two = {"att_db.p_dot": 44.0, "att_ci95_lo_db.p_dot": 43.1, "att_ci95_hi_db.p_dot": 45.0,
           "att_bound.p_dot": "two_sided", "case": "b", "controller": "fs_lqr"}
    assert attenuation_cell(one, "p_dot") == "≥ 41.2"
    assert attenuation_cell(two, "p_dot") == "44.0"
    assert attenuation_cell({}, "p_dot") == "-"
    from rsra_tools.commands.compare import interval_cell
    assert interval_cell(one, "p_dot") == "≥ 41.2 (one-sided)"
    assert interval_cell(two, "p_dot") == "[43.1, 45.0]"
    assert interval_cell({"att_db.p_dot": 44.0}, "p_dot") == "-"   # a sweep's median row
    w = worst_case([one, two])["fs_lqr"]
    assert w["worst"]["p_dot"] == 41.2 and w["worst_case"]["p_dot"] == "a"
    assert w["worst_is_bound"]["p_dot"] is True


def test_an_after_fit_below_the_noise_median_does_not_bound_by_hundreds_of_db():
    # Seen on a 120-kt run: sensed q_dot after = 0.23 se. The Neyman upper limit of the after
    # amplitude collapses to 0 there (its nu = 0 quantile is above the fit), which printed
    # "≥ 404 dB at 95 %" for a 72-dB point estimate. The bound must stay below the point
    # estimate and below what an after level of 0.3 se would give.
    from rsra_tools.analysis.bounds import attenuation_interval
    b, sb = 0.0031411671581517355, 3.415967125682307e-06
    for frac in (0.0, 0.05, 0.23, 0.5, 1.0):
        a, sa = max(frac, 1e-6) * 3.4173008656466245e-06, 3.4173008656466245e-06
        att, lo, hi, bound = attenuation_interval(b, sb, a, sa)
        assert bound == "lower_95" and hi is None
        assert lo <= 20 * math.log10(b / (0.3 * sa)), (frac, lo)   # not past a 0.3-se null
        assert lo <= att, (frac, lo, att)


def test_compare_of_a_sweep_directory_claims_the_one_sided_bound_of_its_worst_case(tmp_path):
    """`rsra compare SWEEP_DIR` reads the cases back from results.csv (strings): a one-sided
    case must still count by its 95 % lower bound in the worst case, as in the sweep itself."""
    import csv
    from rsra_tools.commands.compare import sweep_columns, worst_by_controller
    fields = ["case", "controller", "status", "att_db.p_dot", "att_ci95_lo_db.p_dot",
              "att_ci95_hi_db.p_dot", "att_bound.p_dot"]
    with open(tmp_path / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerow({"case": "floor", "controller": "hhc", "status": "ok", "att_db.p_dot": 44.4,
                    "att_ci95_lo_db.p_dot": 39.7, "att_ci95_hi_db.p_dot": "",
                    "att_bound.p_dot": "lower_95"})
        w.writerow({"case": "resolved", "controller": "hhc", "status": "ok",
                    "att_db.p_dot": 42.3, "att_ci95_lo_db.p_dot": 41.0,
                    "att_ci95_hi_db.p_dot": 43.5, "att_bound.p_dot": "two_sided"})
    wc = worst_by_controller(sweep_columns(tmp_path))["hhc"]
    assert wc["worst"]["p_dot"] == 39.7 and wc["worst_case"]["p_dot"] == "floor"
    assert wc["worst_is_bound"]["p_dot"] is True
