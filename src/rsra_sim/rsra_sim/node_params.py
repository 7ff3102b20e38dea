"""Simulator settings from node parameters, shared by ``sim_node`` and ``sas_node``.

Both nodes take ``simulator_file``, ``overrides_yaml`` and ``step_rate_hz`` and must agree
on the resulting settings (the SAS is discretised at the simulator's rate); a bad value is
reported against the parameter that supplied it. No rclpy here.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from rsra_common.node_common import ParamError

if TYPE_CHECKING:
    from .settings import SimulatorSettings

__all__ = ["load_settings_param"]


def load_settings_param(simulator_file: str, overrides_yaml: str,
                        step_rate_hz: float) -> SimulatorSettings:
    """Simulator settings from the node parameters; a bad value names its parameter.

    Parameters
    ----------
    simulator_file : str
        The simulator YAML file.
    overrides_yaml : str
        A YAML mapping merged into the file's settings (empty or blank: none).
    step_rate_hz : float
        Overrides the file's rate when > 0 [Hz].

    Returns
    -------
    SimulatorSettings

    Raises
    ------
    ParamError
        ``overrides_yaml`` if it is not valid YAML or not a mapping; and any ConfigError
        of the settings, reported against the parameter that supplied the offending
        field (``step_rate_hz``, ``overrides_yaml`` or ``simulator_file``).
    """
    import yaml
    from rsra_common.config import ConfigError
    from .settings import load_simulator_settings
    overrides = {}
    if overrides_yaml.strip():
        try:
            overrides = yaml.safe_load(overrides_yaml)
        except yaml.YAMLError as exc:
            raise ParamError("overrides_yaml", f"not valid YAML: {exc}") from None
        if not isinstance(overrides, dict):
            raise ParamError("overrides_yaml", "expected a YAML mapping")
    if step_rate_hz > 0:
        overrides = dict(overrides, step_rate_hz=step_rate_hz)
    try:
        return load_simulator_settings(simulator_file, overrides)
    except ConfigError as exc:
        top = exc.field.split(".")[0].split("[")[0]
        if top == "step_rate_hz" and step_rate_hz > 0:
            which = "step_rate_hz"
        elif top in overrides:
            which = "overrides_yaml"
        else:
            which = "simulator_file"
        raise ParamError(which, str(exc)) from None
