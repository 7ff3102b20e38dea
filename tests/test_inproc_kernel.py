"""The compiled in-process loop (rsra_tools.runs.inproc_kernel) against the Python loop over
the cores: the same scenario and seed give the same rows to the bit (issue 29)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rsra_tools.runs.inproc import run_inproc
from rsra_tools.runs.scenario import load_scenario

#: Linear-plant scenarios the compiled loop serves, chosen to reach each of its branches:
#: SAS + controller (rotor_and_filter, azimuth-domain filters, switch-on at 1 s), open loop
#: (no controller), filter-only and full-state feedback, time-domain filters, ideal sensors
#: (no noise draws), a sensor delay, the tail rotor, the rotor 5 % slow (azimuth filters off
#: their design increment) and a perturbed rotor. The blade-element plant runs the Python loop
#: (its compiled step rounds differently in the last bit: see compiled_loop.unsupported).
SCENARIOS = ("hover", "hover_open_loop", "hover_filter_only", "hover_full_state",
             "hover_time_filters", "hover_ideal_sensors", "hover_sensor_delay",
             "hover_tail_rotor", "hover_omega_m5pct_azimuth", "hover_rotor_perturbed",
             "hover_blade_element_linearised_gains", "hover_blade_element_lag",
             "hover_blade_element_robust")


def _fields(r) -> dict:
    return {f.name: getattr(r, f.name) for f in dataclasses.fields(r)
            if f.name not in ("wall_s", "cpu_s", "loop")}


def _assert_same(a, b) -> None:
    fa, fb = _fields(a), _fields(b)
    for name, va in fa.items():
        vb = fb[name]
        if isinstance(va, np.ndarray):
            assert va.dtype == vb.dtype and va.shape == vb.shape, name
            assert va.tobytes() == vb.tobytes(), f"{name} differs"
        else:
            assert va == vb, name


@pytest.mark.parametrize("name", SCENARIOS)
def test_compiled_loop_is_the_python_loop(name):
    """Every RunArrays row of 1.6 s (the controller switched on at 1 s and fading in) is the
    Python loop's, byte for byte; the compiled loop ran. Mutations (on hover): the encoder's count
    centre (`+ 0.5`) left out of `_sense`: azimuth and MBC rows differ, fails; the SAS's
    roll-rate low-pass updated before its output: sas rows differ, fails; the accelerometer
    noise not scaled by its standard deviation: accel rows differ, fails."""
    sc = load_scenario(name)
    py = run_inproc(sc, n_steps=800, loop="python")
    co = run_inproc(sc, n_steps=800, loop="compiled")
    assert co.loop == "compiled" and py.loop.startswith("python")
    assert co.steps == py.steps == 800
    _assert_same(py, co)


def test_compiled_loop_without_blade_sensors():
    """No blade sensors: NaN blade and MBC rows after the noise draw, the controller's
    inputs non-finite, its watchdog stale; the same rows as the Python loop. Mutation: the
    NaN written before the draw is skipped (`if not S[18]` dropped): finite MBC rows, fails."""
    sc = load_scenario("hover")
    sc = dataclasses.replace(sc, simulator_settings=dataclasses.replace(
        sc.simulator_settings, blade_sensors=False))
    py = run_inproc(sc, n_steps=700, loop="python")
    co = run_inproc(sc, n_steps=700, loop="compiled")
    assert np.isnan(co.mbc).all() and co.vib_flags[:, 2].all()
    _assert_same(py, co)


def test_compiled_loop_without_rows():
    """``record=False`` runs the same steps and counts (no rows)."""
    sc = load_scenario("hover")
    co = run_inproc(sc, n_steps=300, record=False)
    py = run_inproc(sc, n_steps=300, record=False, loop="python")
    assert co.loop == "compiled" and co.steps == py.steps == 300
    assert co.command_age == py.command_age == (300, 0, 0)


def test_compiled_loop_diverges_as_the_python_loop():
    """A guard bound below the start's roll attitude trips on step 0's apply in both loops:
    the same message (state, value, bound, time, step), the same steps and rows. Mutation:
    the core's step counter left at the tripped step (`core.k = k`): the message's time and
    step are one step early, fails."""
    sc = load_scenario("hover")
    st = sc.simulator_settings
    bounds = dict(st.guard_bounds, q=1e-5)
    sc = dataclasses.replace(sc, simulator_settings=dataclasses.replace(st, guard_bounds=bounds))
    py = run_inproc(sc, n_steps=400, loop="python")
    co = run_inproc(sc, n_steps=400, loop="compiled")
    assert py.diverged and py.diverged == co.diverged
    assert py.steps == co.steps < 400
    _assert_same(py, co)


@pytest.mark.parametrize("name,why", [("hover_no_rotor_sensors", "estimator"),
                                      ("hover_pilot_station", "off the c.g."),
                                      ("hover_omega_ramp", "ramp")])
def test_unsupported_runs_python(name, why):
    """What the compiled loop does not serve runs the Python loop ("auto"), which says why;
    "compiled" refuses."""
    sc = load_scenario(name)
    r = run_inproc(sc, n_steps=5)
    assert r.loop.startswith("python (") and why in r.loop
    with pytest.raises(ValueError, match="compiled loop cannot"):
        run_inproc(sc, n_steps=5, loop="compiled")
