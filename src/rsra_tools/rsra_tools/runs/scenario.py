"""Run scenarios: one small YAML file under ``config/scenarios/`` layered on the defaults.

A scenario names what differs from the paper's hover case::

    description: rotor speed 2 % above the design value
    duration_s: 4.0                  # simulated time [s]
    seed: 0
    clock_mode: lockstep             # or realtime
    vibration_controller: true       # false: open loop (SAS only)
    simulator: {rotor: {omega_scale: 1.02}}   # merged into config/simulator.yaml
    controller: {mode: filter_only}           # merged into config/controller.yaml
    controller_type: fs_lqr          # or hhc (the T-matrix HHC baseline)
    hhc: {alpha: 0.5}                         # merged into config/hhc.yaml
    loop_check: {min_damping: 0.02, warn_damping: 0.05, allow_low_margin: false}

Everything is validated on load, before any process starts; an unknown key or
a bad value raises :class:`~rsra_common.config.ConfigError` naming it.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TypedDict

from rsra_common.config import (ConfigError, check_keys, get_bool, get_choice, get_int,
                                get_number, get_str, load_yaml)
from rsra_common.model import RotorcraftModel, load_model
from rsra_common.paths import config_dir

if TYPE_CHECKING:
    from rsra_sim.settings import SimulatorSettings
    from vibration_controller.hhc import HhcSettings
    from vibration_controller.settings import ControllerSettings

__all__ = ["Scenario", "load_scenario", "scenario_names", "scenario_path", "CONTROLLER_TYPES",
           "realtime_defaults", "REALTIME_DEFAULTS", "LoopCheck", "parse_loop_check"]

_KEYS = {"description", "duration_s", "seed", "clock_mode", "step_rate_hz", "vibration_controller",
         "sas", "simulator", "controller", "model_file", "controller_type", "hhc",
         "loop_check"}
#: Vibration controllers a scenario can fly.
CONTROLLER_TYPES = ("fs_lqr", "hhc")


@dataclass(frozen=True)
class LoopCheck:
    """What ``rsra run`` demands of the discrete closed loop before it flies it.

    ``min_damping``: the least damping ratio of the loop's oscillatory modes (|Im s| > 1
    rad/s, ``s = log(lambda) / dt``) below which the run is refused (exit 2) unless
    ``allow_low_margin``; ``warn_damping``: below this it warns."""

    min_damping: float = 0.02
    warn_damping: float = 0.05
    allow_low_margin: bool = False


def parse_loop_check(d: object) -> LoopCheck:
    """The scenario's ``loop_check`` mapping, validated.

    Parameters
    ----------
    d : mapping or None
        ``min_damping``, ``warn_damping`` (>= min_damping), ``allow_low_margin``; None: the
        defaults.

    Returns
    -------
    LoopCheck

    Raises
    ------
    ConfigError
        Naming the field: not a mapping, an unknown key, or a bad value.
    """
    if d is None:
        return LoopCheck()
    if not isinstance(d, dict):
        raise ConfigError("loop_check", "expected a mapping (min_damping, warn_damping, "
                                        "allow_low_margin)")
    check_keys(d, ("min_damping", "warn_damping", "allow_low_margin"), "loop_check")
    lo = get_number(d, "min_damping", "loop_check", LoopCheck.min_damping, minimum=0.0,
                    maximum=1.0)
    warn = get_number(d, "warn_damping", "loop_check", max(LoopCheck.warn_damping, lo),
                      minimum=0.0, maximum=1.0)
    if warn < lo:
        raise ConfigError("loop_check.warn_damping", f"must be >= min_damping {lo:g}, "
                                                     f"got {warn:g}")
    return LoopCheck(lo, warn, get_bool(d, "allow_low_margin", "loop_check", False))


@dataclass(frozen=True)
class Scenario:
    """A fully resolved and validated run description."""

    name: str
    description: str
    duration_s: float
    seed: int
    clock_mode: str
    step_rate_hz: float
    vibration_controller: bool
    sas: bool
    model_file: str
    simulator_file: str
    controller_file: str
    simulator_overrides: dict[str, Any] = field(default_factory=dict)
    controller_overrides: dict[str, Any] = field(default_factory=dict)
    # Resolved (validated) objects, for the in-process runner and the record.
    model: RotorcraftModel = field(kw_only=True)
    simulator_settings: SimulatorSettings = field(kw_only=True)
    controller_settings: ControllerSettings = field(kw_only=True)
    controller_type: str = "fs_lqr"
    hhc_file: str = ""
    hhc_overrides: dict[str, Any] = field(default_factory=dict)
    hhc_settings: HhcSettings = field(kw_only=True)
    loop_check: LoopCheck = field(default_factory=LoopCheck)

    @property
    def n_steps(self) -> int:
        """Steps of the run, ``round(duration_s * step_rate_hz)``."""
        return int(round(self.duration_s * self.step_rate_hz))


def scenario_dir() -> Path:
    """The shipped scenarios' directory (``config/scenarios``)."""
    return config_dir() / "scenarios"


def scenario_names() -> list[str]:
    """The shipped scenarios' names, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def scenario_path(name_or_path: str) -> Path:
    """The file of a scenario.

    Parameters
    ----------
    name_or_path : str
        A ``.yaml``/``.yml`` path that exists, or the name of a shipped scenario.

    Returns
    -------
    Path

    Raises
    ------
    ConfigError
        ``--scenario``: neither, naming the known scenarios.
    """
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    p = scenario_dir() / f"{name_or_path}.yaml"
    if not p.exists():
        raise ConfigError("--scenario", f"unknown scenario {name_or_path!r} "
                                        f"(known: {', '.join(scenario_names())})")
    return p


class _RealtimeDefaults(TypedDict):
    pipeline_steps: int
    missed_command: str
    advance_nrev_max_steps: int


#: What real time runs with unless the scenario says otherwise (docs/notes/link.md: measured
#: against the plain hold, in process under modelled slips and in real time under load).

REALTIME_DEFAULTS: _RealtimeDefaults = {"pipeline_steps": 1, "missed_command": "advance_nrev",
                     "advance_nrev_max_steps": 25}


def realtime_defaults(sim_over: dict[str, Any], ctl_over: dict[str, Any], controller_file: str,
                      control_names: Sequence[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The overrides with the real-time defaults filled in where the scenario is silent.

    - ``simulator.actuation.pipeline_steps: 1`` (the two-tick pipeline: a command up to a
      period late is still on time) and, with it, ``controller.loop_delay_steps`` one step
      more than the scenario's (or controller.yaml's), the fixed delay the design then
      compensates; a scenario that sets ``pipeline_steps`` keeps both as written;
    - ``simulator.actuation.missed_command: advance_nrev`` (a missed command's N/rev part
      moves on in phase instead of standing still), for up to
      ``advance_nrev_max_steps: 25`` missed steps (50 ms at 500 Hz) before it goes stale: a
      stall of a few tens of ms rides through (docs/notes/stalls.md).

    Parameters
    ----------
    sim_over, ctl_over : dict
        The scenario's simulator.yaml and controller.yaml overrides (not modified).
    controller_file : str
        controller.yaml, for the loop delay the scenario does not set.
    control_names : sequence of str
        The model's controls.

    Returns
    -------
    (dict, dict)
        The two overrides with the defaults filled in; unchanged when controller.yaml
        with ``ctl_over`` does not load (the caller's load then names the field).
    """
    from vibration_controller.controller import load_controller_settings
    act = dict(sim_over.get("actuation") or {})
    ctl = dict(ctl_over)
    if "pipeline_steps" not in act:
        act["pipeline_steps"] = REALTIME_DEFAULTS["pipeline_steps"]
        try:
            base = load_controller_settings(controller_file, control_names, ctl_over)
        except ConfigError:
            return sim_over, ctl_over       # refused, naming the field, by the caller's load
        ctl["loop_delay_steps"] = base.loop_delay_steps + REALTIME_DEFAULTS["pipeline_steps"]
    act.setdefault("missed_command", REALTIME_DEFAULTS["missed_command"])
    act.setdefault("advance_nrev_max_steps", REALTIME_DEFAULTS["advance_nrev_max_steps"])
    return dict(sim_over, actuation=act), ctl


class _PlainFields(TypedDict):
    """The scenario's own fields, before any settings file is loaded."""

    name: str
    description: str
    duration_s: float
    seed: int
    clock_mode: str
    step_rate_hz: float
    vibration_controller: bool
    sas: bool
    model_file: str
    simulator_file: str
    controller_file: str


class _Overrides(NamedTuple):
    """The scenario's mappings merged into simulator.yaml, controller.yaml and hhc.yaml."""

    simulator: dict[str, Any]
    controller: dict[str, Any]
    hhc: dict[str, Any]


def load_scenario(name_or_path: str = "hover", *, duration_s: float | None = None,
                  clock_mode: str | None = None, seed: int | None = None,
                  step_rate_hz: float | None = None,
                  controller_type: str | None = None) -> Scenario:
    """Load, layer and validate a scenario; command-line values override the file's.

    Parameters
    ----------
    name_or_path : str
        A scenario under ``config/scenarios/`` by name, or a path to a ``.yaml`` file.
    duration_s, clock_mode, seed, step_rate_hz, controller_type : optional
        Command-line values; each replaces the file's key of the same name when given.

    Returns
    -------
    Scenario
        Every field resolved, with the validated model and simulator, controller and HHC
        settings.

    Raises
    ------
    ConfigError
        Naming the field and the scenario file: an unknown scenario, an unknown key, a bad
        value, or a value the layered settings files refuse.
    """
    path = scenario_path(name_or_path)
    d = load_yaml(path)
    src = str(path)
    try:
        check_keys(d, _KEYS)
        for key, value in (("duration_s", duration_s), ("clock_mode", clock_mode),
                           ("seed", seed), ("step_rate_hz", step_rate_hz),
                           ("controller_type", controller_type)):
            if value is not None:
                d[key] = value
        ctype, over = _controller_type_and_overrides(d)
        plain = _plain_fields(d, path)
        loop_check = parse_loop_check(d.get("loop_check"))
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.reason, src) from None
    from rsra_common.interfaces import period_ns
    try:
        period_ns(plain["step_rate_hz"])
    except ValueError as exc:
        raise ConfigError("step_rate_hz", str(exc), src) from None
    model, _ = load_model(plain["model_file"])
    sim_over = dict(over.simulator, step_rate_hz=plain["step_rate_hz"])
    ctl_over = over.controller
    if plain["clock_mode"] == "realtime":
        sim_over, ctl_over = realtime_defaults(sim_over, ctl_over, plain["controller_file"],
                                               model.control_names)
    sim_settings, ctl_settings = _load_settings(plain, model, sim_over, ctl_over, src)
    hhc_file = str(config_dir() / "hhc.yaml")
    hhc_settings = _load_hhc_settings(hhc_file, model, ctl_settings, over.hhc, src)
    return Scenario(**plain, simulator_overrides=sim_over, controller_overrides=ctl_over,
                    model=model, simulator_settings=sim_settings,
                    controller_settings=ctl_settings, controller_type=ctype, hhc_file=hhc_file,
                    hhc_overrides=over.hhc, hhc_settings=hhc_settings, loop_check=loop_check)


def _controller_type_and_overrides(d: Mapping[str, Any]) -> tuple[str, _Overrides]:
    """``controller_type`` and the three override mappings (ConfigError unless mappings)."""
    hhc_over = d.get("hhc") or {}
    if not isinstance(hhc_over, dict):
        raise ConfigError("hhc", "expected a mapping of hhc.yaml overrides")
    ctype = get_choice(d, "controller_type", CONTROLLER_TYPES, "", "fs_lqr")
    sim_over = d.get("simulator") or {}
    ctl_over = d.get("controller") or {}
    if not isinstance(sim_over, dict):
        raise ConfigError("simulator", "expected a mapping of simulator.yaml overrides")
    if not isinstance(ctl_over, dict):
        raise ConfigError("controller", "expected a mapping of controller.yaml overrides")
    return ctype, _Overrides(sim_over, ctl_over, hhc_over)


def _plain_fields(d: Mapping[str, Any], path: Path) -> _PlainFields:
    """The scenario's own fields, validated (ConfigError naming the key)."""
    duration = get_number(d, "duration_s", "", 4.0, minimum=0.0, exclusive_minimum=True)
    rate = get_number(d, "step_rate_hz", "", 500.0, minimum=1.0, maximum=20000.0)
    model_file = str(config_dir() / get_str(d, "model_file", "", "rsra_hover_model.yaml"))
    return _PlainFields(
        name=path.stem, description=str(d.get("description", "")),
        duration_s=duration, seed=get_int(d, "seed", "", 0, minimum=0, maximum=2**63 - 1),
        clock_mode=get_choice(d, "clock_mode", ("lockstep", "realtime"), "", "lockstep"),
        step_rate_hz=rate,
        vibration_controller=get_bool(d, "vibration_controller", "", True),
        sas=get_bool(d, "sas", "", True),
        model_file=model_file,
        simulator_file=str(config_dir() / "simulator.yaml"),
        controller_file=str(config_dir() / "controller.yaml"),
    )


def _load_settings(plain: _PlainFields, model: RotorcraftModel, sim_over: dict[str, Any],
                   ctl_over: dict[str, Any], src: str
                   ) -> tuple[SimulatorSettings, ControllerSettings]:
    """simulator.yaml and controller.yaml with the scenario's overrides (ConfigError naming
    the field and the scenario file)."""
    from rsra_sim.settings import load_simulator_settings
    from vibration_controller.controller import load_controller_settings
    try:
        sim_settings = load_simulator_settings(plain["simulator_file"], sim_over)
    except ConfigError as exc:
        raise ConfigError(f"simulator.{exc.field}", exc.reason, src) from None
    try:
        ctl_settings = load_controller_settings(plain["controller_file"], model.control_names,
                                                ctl_over)
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.reason, src) from None
    return sim_settings, ctl_settings


def _load_hhc_settings(hhc_file: str, model: RotorcraftModel, c: ControllerSettings,
                       hhc_over: dict[str, Any], src: str) -> HhcSettings:
    """hhc.yaml with the scenario's overrides, on the FS-LQR controller's supervision unless
    hhc.yaml says otherwise (ConfigError naming the field and the scenario file)."""
    from vibration_controller.hhc import HhcSettings, load_hhc_settings
    same = HhcSettings(enabled=c.enabled, switch_on_time_s=c.switch_on_time_s,
                       fade_time_s=c.fade_time_s, outputs=c.outputs,
                       authority_rad=c.authority_rad, rate_limit_rad_s=c.rate_limit_rad_s,
                       stale_after_periods=c.stale_after_periods)
    try:
        return load_hhc_settings(hhc_file, model.control_names, hhc_over, base=same)
    except ConfigError as exc:
        raise ConfigError(exc.field, exc.reason, src) from None
