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
