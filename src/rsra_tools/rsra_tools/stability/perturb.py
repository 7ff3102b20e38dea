"""Plant perturbations for margins and robust constraints (pure: no rclpy).

A :class:`Perturbation` names one physical change to the PLANT a scenario flies (the
controller stays as designed): its unit, how a value becomes simulator overrides, and the
search limits of ``rsra margins``' bisection. The blade-element parameters change in the
plant's own file (``simulator.blade_element.overrides``), so the plant is re-trimmed and
re-linearised with them; the rotor speed moves through ``simulator.rotor.omega_scale`` (the
plant's Omega, as a governor error would: time-domain filters stay tuned to the design Omega,
azimuth filters follow the rotor); the delays change the loop, not the linearisation.

Values are in the perturbation's unit, signed: ``omega = -2`` is Omega 2 % low,
``hub_height = 0.5`` the hub 0.5 ft higher (``rotor.hub_ft.z`` 0.5 ft more negative, z down).

Public API::

    PERTURBATIONS                      name -> Perturbation (the table's order)
    perturbed_scenario(sc, {name: value, ...})   the scenario on the changed plant
    corners({name: size, ...})         every sign combination, for robust constraints

Air density changes the Lock number with it (gamma = rho a c R^4 / I_beta at a fixed blade);
the Lock number alone changes the blade's inertia at a fixed density.
"""
from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass
from typing import Any, Mapping

from rsra_common.config import ConfigError, deep_merge

__all__ = ["Perturbation", "PERTURBATIONS", "perturbed_scenario", "simulator_overrides",
           "corners", "blade_element_values", "delay_limit_down", "PLANT_PERTURBATIONS",
           "DELAY_PERTURBATIONS"]


@dataclass(frozen=True)
class Perturbation:
    """One plant change.

    Attributes
    ----------
    name : str              key (``omega``, ``lag_damper``, ...)
    label : str             as printed (``Omega``, ``lag damper``, ...)
    unit : str              of the value: ``%`` (relative to the scenario's plant), ``ft``,
                            ``steps`` (of the step rate)
    limit_down, limit_up : float   bisection bounds (limit_down <= 0 <= limit_up) in ``unit``
    tolerance : float       bisection resolution in ``unit`` (1 for steps: exact)
    kind : str              ``blade_element`` (a key of blade_element.yaml), ``rotor_speed``
                            or ``delay`` (a simulator key in steps)
    keys : tuple            the blade_element.yaml paths it scales (``rotor.lag.damper...``)
                            or, for a delay, the simulator.yaml path
    """

    name: str
    label: str
    unit: str
    limit_down: float
    limit_up: float
    tolerance: float
    kind: str
    keys: tuple = ()

    def describe(self, value: float, rate_hz: float | None = None) -> str:
        """``value`` as printed: ``+2 %``, ``-0.5 ft``, ``+3 steps`` (``(+6 ms)`` with ``rate_hz``).

        Parameters
        ----------
        value : float
            The change, in the perturbation's ``unit``.
        rate_hz : float, optional
            The step rate [Hz]; for a delay, adds the change in milliseconds.

        Returns
        -------
        str
        """
        if self.unit == "steps":
            ms = f" ({1e3 * value / rate_hz:+.0f} ms)" if rate_hz else ""
            return f"{value:+.0f} steps{ms}"
        return f"{value:+.3g} {self.unit}"


def _p(name, label, unit, lo, hi, tol, kind, *keys) -> Perturbation:
    return Perturbation(name, label, unit, float(lo), float(hi), float(tol), kind, tuple(keys))


#: The table's rows, in order.
PERTURBATIONS: dict[str, Perturbation] = {p.name: p for p in (
    _p("omega", "Omega", "%", -10, 10, 0.02, "rotor_speed"),
    _p("lag_damper", "lag damper", "%", -90, 200, 0.2, "blade_element",
       "rotor.lag.damper_ft_lb_s_rad"),
    _p("lock_number", "Lock number", "%", -50, 50, 0.1, "blade_element", "rotor.lock_number"),
    _p("air_density", "air density", "%", -40, 20, 0.1, "blade_element",
       "atmosphere.density_slug_ft3", "rotor.lock_number"),
    _p("ixx", "Ixx", "%", -60, 100, 0.2, "blade_element", "fuselage.inertia_slug_ft2.xx"),
    _p("iyy", "Iyy", "%", -60, 100, 0.2, "blade_element", "fuselage.inertia_slug_ft2.yy"),
    _p("weight", "gross weight", "%", -30, 30, 0.05, "blade_element", "fuselage.weight_lb"),
    _p("hub_height", "hub height", "ft", -3, 3, 0.01, "blade_element", "rotor.hub_ft.z"),
    _p("accel_delay", "accelerometer delay", "steps", 0, 25, 1, "delay",
       "sensors.accelerometer.delay_steps"),
    _p("command_delay", "command delay", "steps", 0, 25, 1, "delay",
       "actuation.pipeline_steps"),
)}
PLANT_PERTURBATIONS = tuple(n for n, p in PERTURBATIONS.items() if p.kind != "delay")
DELAY_PERTURBATIONS = tuple(n for n, p in PERTURBATIONS.items() if p.kind == "delay")


def _get(d: Mapping, path: str) -> Any:
    for k in path.split("."):
        d = d[k]
    return d


def _nest(path: str, value) -> dict:
    out: Any = value
    for k in reversed(path.split(".")):
        out = {k: out}
    return out


def blade_element_values(sc) -> dict:
    """The scenario's blade-element file with its overrides merged (the plant as flown).

    Parameters
    ----------
    sc : Scenario
        The scenario (its ``simulator_settings.blade_element_file``, default the shipped
        ``blade_element.yaml``, and ``blade_element_overrides``).

    Returns
    -------
    dict
        The merged blade-element values.

    Raises
    ------
    rsra_common.config.ConfigError
        The file cannot be read as YAML (:func:`rsra_common.config.load_yaml`).
    """
    from rsra_common.config import load_yaml
    from rsra_common.paths import config_path
    from pathlib import Path
    st = sc.simulator_settings
    path = Path(st.blade_element_file) if st.blade_element_file else \
        config_path("blade_element.yaml")
    if not path.is_absolute() and not path.exists() and config_path(str(path)).exists():
        path = config_path(str(path))          # a shipped file by its name, as the plant does
    return deep_merge(load_yaml(path), st.blade_element_overrides or {})


def _blade_change(p: Perturbation, value: float, base: Mapping) -> dict:
    over: dict = {}
    for key in p.keys:
        x = float(_get(base, key))
        if p.name == "hub_height":
            new = x - value                    # higher = z more negative (body z down)
        else:
            new = x * (1.0 + value / 100.0)
        over = deep_merge(over, _nest(key, new))
    return over


def simulator_overrides(sc, changes: Mapping[str, float]) -> dict:
    """The simulator overrides (merged onto ``sc.simulator_overrides``) of ``changes``.

    Parameters
    ----------
    sc : Scenario
        The scenario whose plant is changed.
    changes : mapping of str to float
        ``{perturbation name: value in its unit}``: rotor speed scales ``omega_scale``, a
        delay adds steps to the current delay, a blade-element change scales (or, for
        ``hub_height``, shifts) its keys.

    Returns
    -------
    dict
        The merged simulator overrides.

    Raises
    ------
    ConfigError
        An unknown perturbation name, or a blade-element perturbation on a plant that is
        not the blade-element plant.
    """
    over = dict(sc.simulator_overrides or {})
    st = sc.simulator_settings
    base = None
    for name, value in changes.items():
        if name not in PERTURBATIONS:
            raise ConfigError("perturbation", f"unknown {name!r} (known: "
                                              f"{', '.join(PERTURBATIONS)})")
        p = PERTURBATIONS[name]
        if p.kind == "rotor_speed":
            over = deep_merge(over, {"rotor": {"omega_scale": st.omega_scale
                                               * (1.0 + value / 100.0)}})
        elif p.kind == "delay":
            now = _delay_now(sc, p)
            over = deep_merge(over, _nest(p.keys[0], int(round(now + value))))
        else:
            if st.plant != "blade_element":
                raise ConfigError("perturbation", f"{name} changes the blade-element plant; "
                                                  f"{sc.name} flies the {st.plant} plant")
            base = blade_element_values(sc) if base is None else base
            be = _blade_change(p, float(value), base)
            over = deep_merge(over, {"blade_element": {"overrides": be}})
    return over


def _delay_now(sc, p: Perturbation) -> int:
    st = sc.simulator_settings
    if p.name == "accel_delay":
        return int(st.sensors.accelerometer.delay_steps)
    return int(getattr(st.actuation, "pipeline_steps", 0))


def perturbed_scenario(sc, changes: Mapping[str, float]):
    """``sc`` on the plant changed by ``changes``; the controller settings are unchanged.

    Parameters
    ----------
    sc : Scenario
        A :class:`~rsra_tools.runs.scenario.Scenario`.
    changes : mapping of str to float
        ``{perturbation name: value in its unit}``; empty returns ``sc`` itself.

    Returns
    -------
    Scenario
        A copy named ``name[tag]`` with the new simulator overrides and settings.

    Raises
    ------
    ConfigError
        As :func:`simulator_overrides`, or a changed value the plant's validation refuses.
    """
    from rsra_sim.settings import load_simulator_settings
    if not changes:
        return sc
    over = simulator_overrides(sc, changes)
    tag = ",".join(f"{k}{v:+g}" for k, v in changes.items())
    try:
        settings = load_simulator_settings(sc.simulator_file, over)
    except ConfigError as exc:
        raise ConfigError(f"perturbation {tag}: simulator.{exc.field}", exc.reason) from None
    return dataclasses.replace(sc, name=f"{sc.name}[{tag}]", simulator_overrides=over,
                               simulator_settings=settings)


def delay_limit_down(sc, name: str) -> float:
    """How far a delay can be shortened in ``sc`` [steps] (<= 0: to none).

    Parameters
    ----------
    sc : Scenario
        The scenario (its current delays).
    name : str
        A delay perturbation: ``accel_delay`` or ``command_delay``.

    Returns
    -------
    float
        Minus the current delay [steps].

    Raises
    ------
    KeyError
        A name not in ``PERTURBATIONS``.
    """
    return -float(_delay_now(sc, PERTURBATIONS[name]))


def corners(sizes: Mapping[str, float], *, one_at_a_time: bool = True,
            all_corners: bool = True) -> list[dict]:
    """The perturbation sets of a robust constraint.

    Parameters
    ----------
    sizes : mapping of str to float
        ``{perturbation name: size >= 0}`` in each one's unit.
    one_at_a_time : bool
        Include each perturbation at ``+size`` and ``-size`` alone.
    all_corners : bool
        Include every sign combination of all of them at once (only with more than one).

    Returns
    -------
    list of dict
        ``{name: signed value}`` sets, the single ones first.
    """
    names = list(sizes)
    out: list[dict] = []
    if one_at_a_time:
        for n in names:
            out += [{n: float(sizes[n])}, {n: -float(sizes[n])}]
    if all_corners and len(names) > 1:
        for signs in itertools.product((1.0, -1.0), repeat=len(names)):
            out.append({n: s * float(sizes[n]) for n, s in zip(names, signs)})
    return out
