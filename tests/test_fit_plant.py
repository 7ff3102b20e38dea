"""`rsra fit-plant` (issue 19): the transfer matrix against closed forms, the acceptance rules by
hand, bad input refused by key with nothing written (exit 2), a short real fit writing a
calibrated file with the provenance of every value, and the headline table of the shipped
(calibrated) plant against the paper's F, G."""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from rsra_common.config import ConfigError
from rsra_common.paths import config_path
from rsra_tools.studies import fit_plant

REPO = Path(__file__).resolve().parents[1]
BOUNDS = config_path("fit_plant_bounds.yaml")


def _cli(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "rsra_tools.cli", "fit-plant", *args],
                          capture_output=True, text=True, timeout=timeout, cwd=REPO)


class _Model:
    """Six decoupled first-order states x' = -a x + b u, in the target's names."""

    def __init__(self, a, b):
        self.state_names = ("w", "p", "q", "beta_0", "beta_1c", "beta_1s")
        self.control_names = ("B1s", "theta_C", "A1s", "theta_TR")
        self.F = -np.diag(a)
        self.G = np.asarray(b, float)
        self.omega, self.n_blades = 22.0, 5


def test_transfer_matrix_is_the_closed_form_of_first_order_states():
    rng = np.random.default_rng(2)
    a = rng.uniform(1, 30, 6)
    b = rng.normal(size=(6, 4))
    H = fit_plant.target_transfer(_Model(a, b))
    w = 5 * 22.0
    for i, der in enumerate((True, True, True, False, False, False)):
        for j in range(3):
            ref = b[i, j] / (1j * w + a[i]) * (1j * w if der else 1.0)
            assert H[i, j] == pytest.approx(ref, rel=1e-12)


def test_acceptance_rules_by_hand():
    Ht = np.ones((6, 3), complex)
    Ht[1, 1] = 1e-3                          # p_dot / theta_C: a small cross path (-60 dB)
    H = Ht.copy()
    H[1, 0] = 1.2 * np.exp(1j * math.radians(14))     # dominant, inside 25 % and 15 deg
    H[1, 2] = 1.3                                      # dominant, 30 % off
    H[2, 0] = np.exp(1j * math.radians(16))            # dominant, 16 deg off
    H[1, 1] = 10e-3                                    # cross: x10 but -40 dB: ok
    H[0, 0] = 2.9                                      # cross w_dot/B1s x2.9: ok
    H[0, 2] = 0.3                                      # cross w_dot/A1s x0.3: > factor 3, -10 dB
    rows = {(o, i): ok for o, i, _, ok, _, _ in fit_plant.acceptance(H, Ht)}
    assert rows[("p_dot", "B1s")] and rows[("p_dot", "theta_C")] and rows[("w_dot", "B1s")]
    assert not rows[("p_dot", "A1s")] and not rows[("q_dot", "B1s")]
    assert not rows[("w_dot", "A1s")]


def _bounds_file(tmp_path, edit):
    d = yaml.safe_load(BOUNDS.read_text())
    edit(d)
    p = tmp_path / "bounds.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["parameters"].update(wing_area={"lower": 1, "upper": 2, "source": "x"}),
     "parameters.wing_area"),
    (lambda d: d["parameters"]["Ixx"].update(lower=9000.0, upper=8000.0), "parameters.Ixx.upper"),
    (lambda d: d["parameters"]["Iyy"].update(lower=7e4, upper=7e4), "parameters.Iyy.upper"),
    (lambda d: d["parameters"]["hub_x"].pop("source"), "parameters.hub_x.source"),
    (lambda d: d["parameters"]["hub_z"].update(scale="log"), "parameters.hub_z.lower"),
    (lambda d: d["parameters"]["lag_damper_fraction"].update(lower="low"),
     "parameters.lag_damper_fraction.lower"),
])
def test_bad_bounds_are_refused_by_key(tmp_path, edit, field):
    with pytest.raises(ConfigError) as exc:
        fit_plant.load_bounds(_bounds_file(tmp_path, edit))
    assert exc.value.field == field


def test_cli_bad_input_exits_2_naming_the_key_and_writes_nothing(tmp_path):
    out = tmp_path / "cal.yaml"
    bad = _bounds_file(tmp_path, lambda d: d["parameters"]["Ixx"].update(lower=9e3, upper=8e3))
    p = _cli("--bounds", str(bad), "--out", str(out), "--scenario", "")
    assert p.returncode == 2 and "parameters.Ixx.upper" in p.stderr and not out.exists()
    # a target of the wrong shape: the paper's model without its last state
    m = yaml.safe_load(config_path("rsra_hover_model.yaml").read_text())
    m["F"] = [row[:-1] for row in m["F"]]
    tgt = tmp_path / "bad_model.yaml"
    tgt.write_text(yaml.safe_dump(m))
    p = _cli("--target", str(tgt), "--out", str(out), "--scenario", "")
    assert p.returncode == 2 and "F" in p.stderr and not out.exists(), p.stderr


def test_a_trim_failure_inside_the_fit_is_named_and_nothing_written(tmp_path):
    base = yaml.safe_load(config_path("blade_element.yaml").read_text())
    base["trim"]["max_iterations"] = 1
    base["trim"]["tolerance"] = 1e-9
    f = tmp_path / "base.yaml"
    f.write_text(yaml.safe_dump(base))
    out = tmp_path / "cal.yaml"
    p = _cli("--file", str(f), "--out", str(out), "--scenario", "", "--max-nfev", "1")
    assert p.returncode == 2 and "trim:" in p.stderr and "did not converge" in p.stderr
    assert not out.exists()


class _LinearisedTarget:
    """The plant's own full linearisation as a target model (F, G in its MBC names)."""

    def __init__(self, ev):
        self.state_names = tuple(ev.lin.names)
        self.control_names = ("B1s", "theta_C", "A1s", "theta_TR")
        self.F, self.G = ev.lin.A, ev.lin.B
        self.omega, self.n_blades = float(ev.params.omega), int(ev.params.n_blades)


def test_a_short_fit_recovers_a_known_plant_and_stops_at_its_bound(tmp_path):
    """Two fitted inertias (cheap: they do not move the hover trim) against a target made by
    the plant itself at Ixx = 12 000 (inside its bound) and Iyy = 125 000 (beyond its upper
    bound 110 000): the fit recovers Ixx, stops Iyy exactly at its bound and says so, and
    the written file holds the values with their bound and source. Fails if the objective
    does not see the paths the inertias move, or if the box bounds are not enforced."""
    b = fit_plant.load_bounds(_bounds_file(tmp_path, lambda d: [
        d["parameters"][k].update(fit=k in ("Ixx", "Iyy")) for k in d["parameters"]]))
    b = b.without_closed_loop()
    evaluator = fit_plant.PlantEvaluator(b)
    base = evaluator.base_values()                       # the shipped plant, inside its bounds
    inside = {q.name: min(q.upper, max(q.lower, base[q.name])) for q in b.parameters}
    truth = dict(inside, Ixx=12000.0, Iyy=125000.0)
    target = _LinearisedTarget(evaluator.evaluate(truth))
    res = fit_plant.fit_plant(target, b, max_nfev=8, start=dict(inside, Ixx=14500.0, Iyy=70000.0))
    assert res.best.values["Ixx"] == pytest.approx(12000.0, rel=0.02)
    assert res.best.values["Iyy"] == pytest.approx(110000.0, rel=2e-3)   # trf: interior
    assert res.at_bound == {"Ixx": "", "Iyy": "upper"}
    assert res.cost < 0.05 * res.cost_start
    out = fit_plant.write_calibrated(tmp_path / "cal.yaml", res)
    from rsra_sim.blade_element.params import load_blade_element_params
    p = load_blade_element_params(out)
    assert p.inertia[0] == pytest.approx(res.best.values["Ixx"], rel=1e-5)
    text = out.read_text()
    for k in ("xx", "yy"):
        line = next(ln for ln in text.splitlines() if ln.strip().startswith(f"{k}:"))
        assert "fit-plant:" in line and "+/-" in line and "in [" in line
    assert "AT UPPER BOUND" in next(ln for ln in text.splitlines() if ln.strip().startswith("yy:"))
    assert "fixed in the fit" in next(ln for ln in text.splitlines() if "lock_number" in ln)
    assert set(res.sigma) == {"Ixx", "Iyy"} and res.correlation.shape == (2, 2)
    assert text.startswith("# Blade-element") and 'calibration: "calibration (a)' in text


def test_the_shipped_plant_against_the_papers_model_headline_table():
    """`rsra fit-plant --evaluate --fg-only` on the default plant, calibration (a) (F, G only),
    as reported in docs/notes/fit_plant.md: 14 of 18 paths, the fuselage and rotor paths
    counted apart (every flapping response inside, 2 of 5 dominant fuselage paths), the 3
    parameters at a bound named, the hub force about 1 g per rad along the tilt, and the
    paper's gains + SAS a failed prediction: unstable on the lag mode near 28 rad/s."""
    p = _cli("--evaluate", "--fg-only")
    assert p.returncode == 0, p.stderr[-2000:]
    rows = {}
    for ln in p.stdout.splitlines():
        f = ln.split()
        if len(f) == 11 and f[2] in ("dominant", "cross"):
            rows[(f[0], f[1])] = (f[2], float(f[7]), float(f[8]), f[-1] == "yes")
    assert len(rows) == 18
    for o in ("beta_0", "beta_1c", "beta_1s"):
        for i in ("B1s", "theta_C", "A1s"):
            assert rows[(o, i)][3], (o, i)
    assert rows[("q_dot", "theta_C")][3] and rows[("w_dot", "A1s")][3]
    assert "14 of 18 paths inside the acceptance" in p.stdout
    assert ("fuselage paths: 5 of 9 (dominant 2 of 5, failing p_dot/B1s, p_dot/A1s, q_dot/A1s"
            in p.stdout)
    assert "rotor (flapping) paths: 9 of 9" in p.stdout
    bound = next(ln for ln in p.stdout.splitlines() if ln.startswith("at a bound:"))
    assert bound.startswith("at a bound: 3 of 13 fitted parameters: lag_damper_fraction (0.5, "
                            "upper), lock_number"), bound
    assert "swashplate_phase" in bound and "blade weight" in bound
    assert "calibration (a)" in p.stdout.splitlines()[0]
    hub = next(ln for ln in p.stdout.splitlines() if "hub force per rad" in ln)
    assert "[ok" in hub
    cl = next(ln for ln in p.stdout.splitlines() if ln.startswith("closed loop of hover_blade_element"))
    assert "(UNSTABLE)" in cl
    least = next(ln for ln in p.stdout.splitlines() if "least damped root" in ln)
    s = complex(least.split("s = ")[1].split(",")[0].replace(" ", ""))
    assert 1.5 < s.real < 3.0 and 27.0 < s.imag < 29.5, least


def test_the_closed_loop_check_after_out_names_its_failure_and_keeps_the_file(tmp_path):
    """Issue 28: the scenario's closed loop is checked after --out is written; a scenario the
    loop model leaves out (the estimator) and an unknown one exit 2 with a message naming the
    scenario, no traceback, and the written file is kept."""
    out = tmp_path / "cal.yaml"
    for sc, what in (("hover_no_rotor_sensors", "cannot be checked"),
                     ("no_such_scenario", "--scenario no_such_scenario")):
        p = _cli("--evaluate", "--fg-only", "--out", str(out), "--scenario", sc)
        assert p.returncode == 2, (sc, p.stderr[-1500:])
        assert what in p.stderr and "Traceback" not in p.stderr, p.stderr[-1500:]
        assert "was written and is kept" in p.stderr and out.exists()
        out.unlink()


def test_every_shipped_calibrated_value_is_inside_its_sourced_bound():
    # Read straight from the two YAML files (not through the fit's own loader): each
    # parameter of config/fit_plant_bounds.yaml at its key in config/blade_element.yaml.
    import yaml
    from rsra_common.paths import config_path
    from rsra_tools.studies.fit_plant import KNOWN
    from rsra_sim.blade_element.params import load_blade_element_params
    bounds = yaml.safe_load(open(config_path("fit_plant_bounds.yaml")))["parameters"]
    for f in ("blade_element.yaml", "blade_element_robust.yaml"):
        plant = yaml.safe_load(open(config_path(f)))
        p = load_blade_element_params(config_path(f))
        # the relative parameters by their own definitions (not the fit's code)
        e_R_S = p.hinge_offset * p.radius * p.S_beta
        critical = 2.0 * p.I_beta * math.sqrt(e_R_S / p.I_beta) * p.omega
        relative = {"lag_damper_fraction": p.lag_damper / critical,
                    "Ixz_fraction": p.inertia[3] / p.inertia[2]}
        checked = 0
        for name, b in bounds.items():
            assert str(b.get("source", "")).strip(), name
            node = plant
            for part in KNOWN[name][0].split("."):
                node = node.get(part) if isinstance(node, dict) else None
            if node is None:          # not in the file: the plant's default, not calibrated
                continue
            v = relative.get(name, float(node))
            # the file's 6 digits (a fraction recomputed from 6-digit inputs: nu_zeta is
            # sqrt(nu_beta^2 - 1), 11 times as sensitive as nu_beta)
            tol = (2e-4 if name in relative else 1e-5) * abs(v) + 1e-6 * (b["upper"] - b["lower"])
            assert b["lower"] - tol <= v <= b["upper"] + tol, (f, name, v, b["lower"], b["upper"])
            checked += 1
        assert checked >= 12, (f, checked)
        w = p.m_blade * p.g
        assert 200.0 - 0.1 <= w <= 265.0 + 0.1, (f, w)
