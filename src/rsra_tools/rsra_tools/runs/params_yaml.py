"""The ROS 2 parameters of a run's nodes (``params.yaml``), from its scenario (no rclpy).

What each node is told: the files and overrides it loads, the rate, the clock, and which
topics it waits to see matched before the first step (the lockstep handshake).
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from rsra_common import interfaces

from rsra_tools.runs.station_rows import station_recorder, station_waits

if TYPE_CHECKING:
    from rsra_tools.runs.scenario import Scenario

__all__ = ["node_parameters", "COMMAND_SUBSCRIBERS"]

#: A peer answers no step before its command topic has matched the simulator and the
#: recorder (DDS matches each side separately: the recorder seeing the peer is not enough).
COMMAND_SUBSCRIBERS = 2


def node_parameters(sc: Scenario, out: Path, gains_file: Path) -> dict[str, Any]:
    """The ROS 2 parameters (``params.yaml``) of every node of a run.

    Parameters
    ----------
    sc : Scenario
        The resolved scenario.
    out : Path
        The run directory (the recorder's ``bag/`` and, for the FS-LQR controller, the
        ``sensors.yaml`` its estimator reads are under it; this writes ``sensors.yaml``).
    gains_file : Path
        The controller's ``gains.json``.

    Returns
    -------
    dict
        Node name -> ``{"ros__parameters": {...}}``: the simulator, SAS, recorder and the
        vibration controller (FS-LQR or HHC) when the scenario flies one.
    """
    sources = (["sas"] if sc.sas else []) + (["vibration_controller"] if sc.vibration_controller else [])
    n_ctrl = 1 if sc.vibration_controller else 0
    n_sas = 1 if sc.sas else 0
    hhc = getattr(sc, "controller_type", "fs_lqr") == "hhc"
    # The controller subscribes to the fuselage state only in full_state mode.
    # (and in estimated_rotor, whose estimator also takes the applied command)
    mode = sc.controller_settings.mode
    n_ctrl_fus = n_ctrl if mode in ("full_state", "estimated_rotor") and not hhc else 0
    n_ctrl_app = n_ctrl if mode == "estimated_rotor" and not hhc else 0
    # Wait until the recorder (and each consumer) is matched on every topic it needs.
    wait = [f"{interfaces.ACCEL}:{1 + n_ctrl}", f"{interfaces.ROTOR_STATE}:{1 + n_ctrl}",
            f"{interfaces.FUSELAGE_STATE}:{1 + n_ctrl_fus + n_sas}", f"{interfaces.CMD_APPLIED}:{1 + n_ctrl_app}", f"{interfaces.SIM_STATUS}:1",
            f"{interfaces.CLOCK}:{1 + n_ctrl + n_sas}"]
    # ... and the recorder (before it subscribes to the simulator's topics) on the peers'.
    rec_wait = ([f"{interfaces.CMD_SAS}:1"] if sc.sas else []) + (
        [f"{interfaces.CMD_VIBRATION}:1", f"{interfaces.CONTROLLER_STATUS}:1"] if sc.vibration_controller else [])
    sim_over = {k: v for k, v in sc.simulator_overrides.items() if k != "step_rate_hz"}
    params: dict[str, Any] = {
        "rsra_simulator": {"ros__parameters": {
            "model_file": sc.model_file, "simulator_file": sc.simulator_file, "seed": sc.seed,
            "step_rate_hz": float(sc.step_rate_hz), "clock_mode": sc.clock_mode,
            "duration_s": float(sc.duration_s), "lockstep_sources": sources or [""],
            "wait_for_subscribers": wait + station_waits(sc),
            "overrides_yaml": yaml.safe_dump(sim_over) if sim_over else "",
        }},
        "rsra_sas": {"ros__parameters": {
            "simulator_file": sc.simulator_file, "step_rate_hz": float(sc.step_rate_hz),
            "overrides_yaml": yaml.safe_dump(sim_over) if sim_over else "",
            "command_subscribers": COMMAND_SUBSCRIBERS,
        }},
        "rsra_recorder": {"ros__parameters": {"bag_dir": str(out / "bag"),
                                              "wait_for_publishers": rec_wait or [""],
                                              **station_recorder(sc)}},
    }
    if sc.vibration_controller and hhc:
        params["hhc_controller"] = _hhc_parameters(sc)
    elif sc.vibration_controller:
        params["vibration_controller"] = _controller_parameters(sc, out, gains_file)
    return params


def _hhc_parameters(sc: Scenario) -> dict[str, Any]:
    """The HHC node's parameters: the fully resolved settings (hhc.yaml + the scenario +
    the FS-LQR supervision it inherits), so the node flies what the in-process run flies."""
    from vibration_controller.hhc import hhc_settings_to_dict
    resolved = hhc_settings_to_dict(sc.hhc_settings)
    resolved.pop("t_file")
    return {"ros__parameters": dict(
        model_file=sc.model_file, hhc_file=sc.hhc_file,
        overrides_yaml=yaml.safe_dump(resolved),
        t_file=str(sc.hhc_settings.t_file), step_rate_hz=float(sc.step_rate_hz),
        clock_mode=sc.clock_mode, enabled=sc.hhc_settings.enabled,
        switch_on_time_s=float(sc.hhc_settings.switch_on_time_s),
        command_subscribers=COMMAND_SUBSCRIBERS)}


def _controller_parameters(sc: Scenario, out: Path, gains_file: Path) -> dict[str, Any]:
    """The FS-LQR controller node's parameters (writes ``out/sensors.yaml``, the sensors
    its estimator takes its noise from)."""
    from rsra_tools.runs.inproc import scenario_sensors
    from vibration_controller.controller import settings_to_dict
    ctl = settings_to_dict(sc.controller_settings)
    ctl["gains_file"] = str(gains_file)
    ctl["outputs"] = list(ctl["outputs"])
    # file-only sections (not ROS parameters): the design overrides reach the node through
    # gains.json, the estimator section through controller_file
    ctl.pop("estimator", None)
    ctl.pop("design", None)
    (out / "sensors.yaml").write_text(yaml.safe_dump({"sensors": scenario_sensors(sc)}))
    return {"ros__parameters": dict(
        estimator_sensor_file=str(out / "sensors.yaml"),
        model_file=sc.model_file, controller_file=sc.controller_file,
        step_rate_hz=float(sc.step_rate_hz), clock_mode=sc.clock_mode,
        command_subscribers=COMMAND_SUBSCRIBERS, **ctl)}
