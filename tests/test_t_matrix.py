"""The plant an HHC's T is identified on (``studies.t_matrix.nominal_scenario``).

A T is the quasi-static map of the plant the HHC flies; the run identifies it on the
scenario's nominal plant: the same plant (linear or blade-element, the same calibration,
trimmed at the same flight condition) with the scenario's instrument, and none of the
perturbations a robustness case puts on it.
"""
import pytest

BLADE_ELEMENT = ("hover_blade_element", "hover_blade_element_robust", "forward_120kt")


@pytest.mark.parametrize("name", BLADE_ELEMENT)
def test_a_blade_element_scenario_identifies_its_t_on_its_own_plant(name):
    """The nominal plant of an unperturbed blade-element scenario is the plant it flies:
    its simulator settings (plant type, calibration file, trim speed) are the scenario's.

    Mutation tried: keep only ``step_rate_hz`` and ``sensors`` (the earlier behaviour, which
    identified the HHC's T on the LINEAR plant, 67 % off on the blade-element plant): fails
    (``plant`` is ``linear``). Keeping ``plant`` but not ``blade_element.file``: fails for
    ``hover_blade_element_robust``; not the ``trim``: fails for ``forward_120kt``.
    """
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.studies.t_matrix import nominal_scenario
    sc = load_scenario(name, controller_type="hhc")
    nom = nominal_scenario(sc)
    assert nom.simulator_settings.plant == "blade_element"
    assert nom.simulator_settings == sc.simulator_settings
    assert nom.simulator_overrides == sc.simulator_overrides


@pytest.mark.parametrize("name", BLADE_ELEMENT)
def test_a_perturbed_plant_identifies_its_t_on_the_unperturbed_one(name):
    """Omega, the lag damper, the weight and the hub height changed (as ``rsra margins``
    and the robust set change them): the T is identified on the scenario's plant without
    them, so the run flies the T of the design condition.

    Mutation tried: keep ``blade_element.overrides`` whole (the perturbed blade): fails.
    Keep ``rotor`` (Omega): fails.
    """
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.perturb import perturbed_scenario
    from rsra_tools.studies.t_matrix import nominal_scenario
    sc = load_scenario(name, controller_type="hhc")
    pert = perturbed_scenario(sc, {"omega": 2.0, "lag_damper": -20.0, "weight": 5.0,
                                   "hub_height": 0.5})
    assert pert.simulator_settings != sc.simulator_settings
    assert nominal_scenario(pert).simulator_settings == sc.simulator_settings


def test_the_linear_plant_keeps_its_nominal_plant_and_instrument():
    """The linear plant's nominal (the default run's T) is unchanged: a rotor perturbation
    is dropped, the instrument (step rate, sensors) kept.

    Mutation tried: drop ``sensors`` from the kept keys: fails on ``hover_sensor_delay``.
    """
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.studies.t_matrix import nominal_scenario
    hover = load_scenario("hover", controller_type="hhc")
    assert nominal_scenario(hover).simulator_settings == hover.simulator_settings
    pert = load_scenario("hover_rotor_perturbed", controller_type="hhc")
    assert nominal_scenario(pert).simulator_settings == hover.simulator_settings
    delayed = load_scenario("hover_sensor_delay", controller_type="hhc")
    nom = nominal_scenario(delayed).simulator_settings
    assert nom.sensors == delayed.simulator_settings.sensors
    assert nom.plant == "linear"


def test_an_accelerometer_delay_rotates_the_identified_t_by_its_phase():
    """A pure delay of d steps on the accelerometer is, at N/rev, a rotation of every channel's
    (cos, sin) pair by phi = N Omega d dt: the T identified with the delay is R(phi) T, and
    ||T_d - T|| / ||T|| = 2 sin(phi / 2) (0.437 for 2 steps at 500 Hz and N Omega = 110 rad/s:
    the HHC table's "+2 steps" row, docs/notes/margins.md). Closed form, linear hover plant.

    Mutations tried: the delay perturbation not applied (``perturb.simulator_overrides``
    writes ``now`` for ``now + value``): fails (no rotation); the accelerometer's delay line
    one step longer when a delay is set (``rsra_sim.accelerometer``, ``d + 1``): fails (3
    steps' rotation). Not a mutation: the same delay on the command path passes, as it should
    (T is a complex matrix in real form; an input rotation by phi equals the output one).
    """
    import math

    import numpy as np

    from rsra_common.interfaces import period_ns
    from rsra_tools.runs.scenario import load_scenario
    from rsra_tools.stability.perturb import perturbed_scenario
    from rsra_tools.studies.t_matrix import identify_t
    sc = load_scenario("hover", controller_type="hhc")
    d = 2
    dly = perturbed_scenario(sc, {"accel_delay": float(d)})
    kw = dict(settle_revs=2, measure_revs=1)
    T = identify_t(sc, sc.hhc_settings, **kw).T
    Td = identify_t(dly, dly.hhc_settings, **kw).T
    N = sc.hhc_settings.harmonic or sc.model.n_blades
    phi = N * sc.model.omega * d * period_ns(sc.step_rate_hz) * 1e-9
    nc = T.shape[0] // 2
    c, s = math.cos(phi), math.sin(phi)
    # a(t - tau): zc' = c zc - s zs, zs' = s zc + c zs  (rows: cos of each channel, then sin)
    R = np.block([[c * np.eye(nc), -s * np.eye(nc)], [s * np.eye(nc), c * np.eye(nc)]])
    rel = np.linalg.norm(Td - R @ T) / np.linalg.norm(T)
    assert rel < 0.02, rel
    change = np.linalg.norm(Td - T) / np.linalg.norm(T)
    assert change == pytest.approx(2 * math.sin(phi / 2), rel=0.02)
