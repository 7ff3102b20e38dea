"""HHC node: the T-matrix higher-harmonic controller on the simulator's sensor topics.

    ros2 run vibration_controller hhc_node --ros-args -p t_file:=T.yaml [...]

The same topics and semantics as ``controller_node`` (so ``rsra run --controller hhc``
swaps it in): subscribes ``/rsra/fuselage/accel`` and ``/rsra/rotor/state`` (raw CDR; the
azimuth is the HHC's clock), publishes ``/rsra/swashplate/vibration`` (source
``vibration_controller``) and ``/rsra/controller/status`` (mode ``hhc``; the "filter
states" are the harmonics in use and the last measured ones) once per step. A RotorState
for step k triggers control step k; in lockstep the node waits a short grace for the
step-k accelerations (:class:`~vibration_controller.node_shell.StepTriggered`). All numerics live in
:class:`~vibration_controller.hhc.HhcController`.

Parameters: ``model_file``, ``hhc_file`` (config/hhc.yaml), ``overrides_yaml`` (merged; `rsra run`
passes the fully resolved settings, supervision inherited from the FS-LQR controller included,
into its ``hhc`` section), ``t_file``, ``step_rate_hz``, ``clock_mode``,
``lockstep_grace_s`` (start-up); ``enabled``, ``switch_on_time_s``, ``fade_time_s``
(run time, validated).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import yaml
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from rsra_common import interfaces
from rsra_common.cdr import CdrError
from rsra_common.config import ConfigError
from rsra_common.fastspin import SubscriptionSpinner
from rsra_common.model import load_model
from rsra_common.paths import config_path
from rsra_msgs.msg import ControllerStatus, FuselageAccel, RotorState, SwashplateCommand

from .hhc import (TMatrixError, build_hhc_controller, hhc_settings_to_dict, load_hhc_settings,
                  parse_hhc_settings)
from .node_shell import (Refusals, StartupError, StepRing, StepTriggered, declare_clock,
                         changed_settings, declare_command_subscribers, declare_dynamic,
                         fill_status, run_node)

RUNTIME_KEYS = ("enabled", "switch_on_time_s", "fade_time_s")
STARTUP_KEYS = ("model_file", "hhc_file", "overrides_yaml", "t_file", "step_rate_hz",
                "clock_mode", "lockstep_grace_s", "outage_after_s",
                "command_subscribers")


class HhcNode(StepTriggered, Node):
    """The T-matrix HHC vibration-controller node (the module docstring describes it)."""

    def __init__(self):
        super().__init__("hhc_controller", parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self._refuse = Refusals(self.get_logger())
        self.ctrl, self.model = self._declare_and_load()
        s = self.ctrl.settings
        self._accel = np.zeros(6)
        self._accel_step = -1
        self._accel_stamp = -1
        self._accel_ring = StepRing(6)
        self._azimuth = 0.0
        self._rotor_stamp = -1
        self._cmd = SwashplateCommand()
        self._status = ControllerStatus()
        self._status.filter_names = list(self.ctrl.filter_names)
        # "stream" (keep-last 1000), as the FS-LQR node: a recorder stall of 0.2 s must not
        # overwrite unacknowledged commands
        self.pub_cmd = self.create_publisher(SwashplateCommand, interfaces.CMD_VIBRATION, interfaces.qos("stream"))
        self.pub_status = self.create_publisher(ControllerStatus, interfaces.CONTROLLER_STATUS,
                                                interfaces.qos("stream"))
        self._subs = [
            self.create_subscription(FuselageAccel, interfaces.ACCEL, self._on_accel, interfaces.qos("data"),
                                     raw=True),
            self.create_subscription(RotorState, interfaces.ROTOR_STATE, self._on_rotor, interfaces.qos("data"),
                                     raw=True),
        ]
        self.spinner = None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        law = self.ctrl.law
        for w in law.warnings:
            self.get_logger().warning(w)
        self.get_logger().info(
            f"ready: hhc {law.N}/rev, {'enabled' if s.enabled else 'disabled'}, switch-on at "
            f"{s.switch_on_time_s:g} s, update every {s.update_every_revs} rev (settle "
            f"{s.settle_revs}), alpha {s.alpha:g}, T {s.identification} "
            f"({law.check.describe()}"
            + (f"; online estimates re-checked on {law.recheck_against}" if law.rls else "")
            + f"), {1.0 / self.ctrl.period_s:g} Hz {self._clock_mode}, outputs {', '.join(s.outputs)}")

    def _declare_and_load(self):
        def declare(name, default):
            return declare_dynamic(self, name, default)
        model_file = declare("model_file", "") or str(config_path("rsra_hover_model.yaml"))
        hhc_file = declare("hhc_file", "") or str(config_path("hhc.yaml"))
        over_text = declare("overrides_yaml", "")
        t_file = declare("t_file", "")
        self._clock_mode, self._grace_s, self._period_ns = declare_clock(self)
        self._cmd_subscribers = declare_command_subscribers(self)
        try:
            over = yaml.safe_load(over_text) if over_text else {}
        except yaml.YAMLError as exc:
            raise StartupError(f"overrides_yaml: not valid YAML: {exc}") from None
        if not isinstance(over, dict):
            raise StartupError("overrides_yaml: expected a mapping of hhc.yaml overrides")
        model, _ = load_model(model_file)
        base = load_hhc_settings(hhc_file, model.control_names, over)
        values = hhc_settings_to_dict(base)
        for key in RUNTIME_KEYS:
            values[key] = declare(key, values[key])
        settings = parse_hhc_settings(values, model.control_names, prefix="parameter")
        return build_hhc_controller(model_file, settings, self._period_ns * 1e-9,
                                    t_file=t_file or None)

    def _on_set_parameters(self, params):
        new, _ = changed_settings(
            params, STARTUP_KEYS, RUNTIME_KEYS, hhc_settings_to_dict(self.ctrl.settings),
            lambda v: parse_hhc_settings(v, self.model.control_names, prefix="parameter"))
        if isinstance(new, SetParametersResult):
            return new
        self.ctrl.update_settings(replace(new, t_file=self.ctrl.settings.t_file))
        return SetParametersResult(successful=True)

    def make_spinner(self, executor) -> SubscriptionSpinner:
        """Build the lean wait set over the two sensor subscriptions.

        Parameters
        ----------
        executor : rclpy.executors.Executor

        Returns
        -------
        rsra_common.fastspin.SubscriptionSpinner
            Also set as ``self.spinner``.
        """
        self.spinner = SubscriptionSpinner(self, self._subs, executor)
        return self.spinner

    def _on_accel(self, raw: bytes) -> None:
        try:
            self._accel_step, self._accel_stamp = interfaces.accel_from_cdr(raw, self._accel)
        except CdrError as exc:
            self._refuse(interfaces.ACCEL, exc)
            return
        self._accel_ring.put(self._accel_step, self._accel_stamp, self._accel)
        if self._pending is not None and self._inputs_complete(self._pending[0]):
            self._run_pending()

    def _inputs_complete(self, k: int) -> bool:
        return self._accel_step >= k

    def _on_rotor(self, raw: bytes) -> None:
        try:
            k, stamp, azimuth, _omega = interfaces.rotor_azimuth_from_cdr(raw)
        except CdrError as exc:
            self._refuse(interfaces.ROTOR_STATE, exc)
            return
        if not self._new_step(k):
            return
        self._azimuth = azimuth
        self._rotor_stamp = stamp
        self._arm(k, stamp)

    def _control_step(self, k: int, stamp: int) -> None:
        # step k's own accelerations where held (a backlog after a stall), else the latest
        got = self._accel_ring.get(k)
        if got is None and self._accel_step < k and getattr(self, "spinner", None) is not None:
            self.spinner.drain(0)          # its accelerations may be waiting, not yet taken
            got = self._accel_ring.get(k)
        accel, accel_stamp = got if got is not None else (self._accel, self._accel_stamp)
        r = self.ctrl.step(stamp * 1e-9, accel, accel_stamp * 1e-9, self._azimuth,
                           self._rotor_stamp * 1e-9)
        interfaces.fill_command(self._cmd, k, stamp, "vibration_controller", r.u, r.saturated,
                        r.rate_limited, r.stale)
        self._publish(self.pub_cmd, self._cmd)
        st = self._status
        fill_status(st, k, stamp, "hhc", r, self.ctrl.stale_events, self.ctrl.nonfinite_events)
        self._publish(self.pub_status, st)


def main(args=None):
    """Entry point of ``ros2 run vibration_controller hhc_node``.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init``.

    Returns
    -------
    int
        Exit code: 0 on a stop, :data:`rsra_common.node_common.EXIT_PARAM` (2) if the node
        refuses to start (StartupError, ConfigError, TMatrixError or ValueError).
    """
    return run_node(HhcNode, "hhc_controller",
                    (StartupError, ConfigError, TMatrixError, ValueError), args)


if __name__ == "__main__":
    raise SystemExit(main())
