"""Vibration-controller node: N/rev filters + LQR gains on the simulator's sensor topics.

    ros2 run vibration_controller controller_node [--ros-args -p mode:=full_state ...]

Subscribes ``/rsra/fuselage/accel``, ``/rsra/rotor/state`` (and ``/rsra/fuselage/state``
for ``full_state``), publishes ``/rsra/swashplate/vibration`` and
``/rsra/controller/status`` once per simulator step. All numerics live in
:class:`~vibration_controller.controller.VibrationController`; this node only
translates messages, parameters and time.

Step trigger (:class:`~vibration_controller.node_shell.StepTriggered`): the simulator
publishes RotorState last for each step, so a RotorState for step k triggers control step k.
In lockstep the node waits (a short wall-clock grace) for the step-k accelerations (and the
fuselage state or applied command its mode needs) if they have not arrived yet; if they never
do, the step runs on the last valid data and the stamp-based watchdog decides. In real time
the node steps at once with the latest data. Control time is the RotorState stamp (sim time),
never the arrival time.

Input bytes are decoded in any plain CDR encapsulation (XCDR1 or XCDR2, either byte
order; :mod:`rsra_common.cdr`). A message in another encapsulation, or truncated, is
refused: counted (``refused_messages``), logged (at most once a second, with the
reason), and the node carries on; the count is logged again at exit.
"""
from __future__ import annotations

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from rsra_common import interfaces
from rsra_common.cdr import CdrError
from rsra_common.config import ConfigError
from rsra_common.fastspin import SubscriptionSpinner
from rsra_common.model import load_model
from rsra_common.paths import config_path
from rsra_msgs.msg import (ControllerStatus, FuselageAccel, FuselageState, RotorState,
                           SwashplateCommand)

from .controller import (build_controller, load_controller_settings, parse_controller_settings,
                         settings_to_dict)
from .gains import GainsError
from .node_shell import (Refusals, StartupError, StepRing, StepTriggered, declare_clock,
                         changed_settings, declare_command_subscribers, declare_dynamic,
                         fill_status, run_node)

#: Settings that may change while running (validated, previous value kept on error).
RUNTIME_KEYS = ("mode", "enabled", "switch_on_time_s", "fade_time_s", "filter_policy", "outputs",
                "authority_rad", "rate_limit_rad_s", "stale_after_periods")
#: Start-up only parameters.
STARTUP_KEYS = ("model_file", "controller_file", "gains_file", "step_rate_hz", "clock_mode",
                "lockstep_grace_s", "outage_after_s", "command_subscribers", "status_every_steps", "filter_domain",
                "loop_delay_steps",
                "estimator_sensor_file")


class ControllerNode(StepTriggered, Node):
    """The FS-LQR vibration-controller node (the module docstring describes it)."""

    def __init__(self):
        super().__init__("vibration_controller", parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        p = self._declare_and_load()
        self.ctrl, self.model = p
        s = self.ctrl.settings
        self._accel = np.zeros(6)
        self._accel_in = np.zeros(6)   # decode buffer: a refused message must not touch _accel
        self._rotor = np.zeros(6)
        self._rotor_in = np.zeros(6)  # decode buffer: a repeated step must not touch _rotor
        self._azimuth = float("nan")
        self._azimuth_in = float("nan")
        self._az_counts = (0, 0, 0)
        self._fus = np.zeros(8)
        # the inputs by step: a backlog after a stall is worked off on each step's own data
        self._accel_ring = StepRing(6)
        self._fus_ring = StepRing(8)
        self._accel_stamp = -1
        self._accel_step = -1
        self._rotor_stamp = -1
        self._fus_stamp = -1
        self._fus_step = -1
        self._refuse = Refusals(self.get_logger())
        self._cmd = SwashplateCommand()
        self._status = ControllerStatus()
        self._status.filter_names = list(self.ctrl.filter_names)
        # "stream" writers: a recorder that stalls up to 1000 steps loses nothing
        self.pub_cmd = self.create_publisher(SwashplateCommand, interfaces.CMD_VIBRATION,
                                             interfaces.qos("stream"))
        self.pub_status = self.create_publisher(ControllerStatus, interfaces.CONTROLLER_STATUS,
                                                interfaces.qos("stream"))
        # The two per-step inputs arrive as CDR bytes and are decoded straight into the
        # control-law arrays (interfaces.accel_from_cdr / rotor_from_cdr): no message objects.
        self._subs = [
            self.create_subscription(FuselageAccel, interfaces.ACCEL, self._on_accel, interfaces.qos("data"),
                                     raw=True),
            self.create_subscription(RotorState, interfaces.ROTOR_STATE, self._on_rotor, interfaces.qos("data"),
                                     raw=True),
        ]
        self._fus_sub = None
        # estimated_rotor: the applied swashplate input of the previous step (estimator input)
        self._applied = np.zeros(len(self.model.control_names))
        self._applied_step = -1
        self._applied_sub = None
        self._executor = None
        self.spinner = None
        self._sync_fuselage_subscription()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.get_logger().info(
            f"ready: mode {s.mode}, {'enabled' if s.enabled else 'disabled'}, switch-on at "
            f"{s.switch_on_time_s:g} s, {1.0 / self.ctrl.period_s:g} Hz {self._clock_mode}, "
            f"outputs {', '.join(s.outputs)}")

    # -- parameters ----------------------------------------------------------------------
    def _declare_and_load(self):
        def declare(name, default):
            return declare_dynamic(self, name, default)
        model_file = declare("model_file", "") or str(config_path("rsra_hover_model.yaml"))
        controller_file = declare("controller_file", "") or str(config_path("controller.yaml"))
        model, _ = load_model(model_file)
        base = load_controller_settings(controller_file, model.control_names)
        file_values = settings_to_dict(base)
        values = {}
        for key in RUNTIME_KEYS + ("gains_file", "filter_domain", "loop_delay_steps"):
            default = file_values[key]
            if isinstance(default, list):
                default = [float(v) for v in default] if key != "outputs" else list(default)
            values[key] = declare(key, default)
        self._clock_mode, self._grace_s, self._period_ns = declare_clock(self)
        self._cmd_subscribers = declare_command_subscribers(self)
        self._status_every = declare("status_every_steps", 1)
        self._last_switched_on = None
        if not (isinstance(self._status_every, int) and self._status_every >= 1):
            raise StartupError(f"status_every_steps: must be an integer >= 1, got "
                               f"{self._status_every!r}")
        values["estimator"] = dict(file_values["estimator"])   # file-only sections
        sensor_file = declare("estimator_sensor_file", "")
        if not isinstance(sensor_file, str):
            raise StartupError(f"estimator_sensor_file: expected a path, got {sensor_file!r}")
        if sensor_file:
            values["estimator"]["sensor_file"] = sensor_file
        values["design"] = file_values["design"]
        settings = parse_controller_settings(values, model.control_names, prefix="parameter")
        return build_controller(model_file, settings, self._period_ns * 1e-9)

    def _on_set_parameters(self, params):
        new, changes = changed_settings(
            params, STARTUP_KEYS, RUNTIME_KEYS, settings_to_dict(self.ctrl.settings),
            lambda v: parse_controller_settings(v, self.model.control_names, prefix="parameter"))
        if isinstance(new, SetParametersResult):
            return new
        try:
            self.ctrl.update_settings(new)
        except ValueError as exc:   # e.g. an estimator that cannot be designed
            return SetParametersResult(successful=False, reason=str(exc))
        self._sync_fuselage_subscription()
        self.get_logger().info("parameters changed: " + ", ".join(f"{k}={v}" for k, v in changes.items()))
        return SetParametersResult(successful=True)

    # -- inputs --------------------------------------------------------------------------
    def _on_accel(self, raw: bytes) -> None:
        acc = self._accel_in
        try:
            step, stamp = interfaces.accel_from_cdr(raw, acc)
        except CdrError as exc:
            self._refuse(interfaces.ACCEL, exc)
            return
        self._accel[:] = acc
        self._accel_step, self._accel_stamp = step, stamp
        self._accel_ring.put(step, stamp, acc)
        if self._pending is not None and self._inputs_complete(self._pending[0]):
            self._run_pending()

    def _on_fuselage(self, msg: FuselageState) -> None:
        interfaces.fuselage_array(msg, self._fus)
        self._fus_stamp = interfaces.stamp_ns_of(msg)
        self._fus_step = msg.step
        self._fus_ring.put(msg.step, self._fus_stamp, self._fus)
        if self._pending is not None and self._inputs_complete(self._pending[0]):
            self._run_pending()

    def _on_applied(self, msg: SwashplateCommand) -> None:
        if msg.step > self._applied_step:
            self._applied[:] = (msg.b1s, msg.theta_c, msg.a1s, msg.theta_tr)
            self._applied_step = msg.step
        if self._pending is not None and self._inputs_complete(self._pending[0]):
            self._run_pending()

    def _sync_fuselage_subscription(self) -> None:
        """Subscribe to FuselageState only while the mode feeds the fuselage back (or the
        estimator needs the rate gyros), to the applied command only for the estimator.

        (One message and one deserialization less per step in the paper's mode.)
        """
        want_applied = self.ctrl.settings.mode == "estimated_rotor"
        if want_applied and self._applied_sub is None:
            self._applied_sub = self.create_subscription(SwashplateCommand, interfaces.CMD_APPLIED,
                                                         self._on_applied, interfaces.qos("data"))
        elif not want_applied and self._applied_sub is not None:
            self.destroy_subscription(self._applied_sub)
            self._applied_sub = None
        if self.ctrl.needs_fuselage and self._fus_sub is None:
            self._fus_sub = self.create_subscription(FuselageState, interfaces.FUSELAGE_STATE,
                                                     self._on_fuselage, interfaces.qos("data"))
        elif not self.ctrl.needs_fuselage and self._fus_sub is not None:
            self.destroy_subscription(self._fus_sub)
            self._fus_sub = None
            self._fus_step = -1
        if self._executor is not None:
            self.make_spinner(self._executor)

    def make_spinner(self, executor) -> SubscriptionSpinner:
        """Build the lean wait set over the current sensor subscriptions (rebuilt on mode change).

        Parameters
        ----------
        executor : rclpy.executors.Executor
            The node's executor; kept, so a mode change can rebuild the spinner.

        Returns
        -------
        rsra_common.fastspin.SubscriptionSpinner
            Also set as ``self.spinner``.
        """
        self._executor = executor
        subs = self._subs + [x for x in (self._fus_sub, self._applied_sub) if x is not None]
        self.spinner = SubscriptionSpinner(self, subs, executor)
        return self.spinner

    def _inputs_complete(self, k: int) -> bool:
        return (self._accel_step >= k and (not self.ctrl.needs_fuselage or self._fus_step >= k)
                and (self._applied_sub is None or self._applied_step >= k - 1))

    def _on_rotor(self, raw: bytes) -> None:
        # Malformed (fewer than 3 MBC coordinates): NaN, rejected by the non-finite path.
        try:
            k, stamp = interfaces.rotor_from_cdr(raw, self._rotor_in, strict=False)
        except CdrError as exc:
            self._refuse(interfaces.ROTOR_STATE, exc)
            return
        self._azimuth_in = interfaces.rotor_azimuth_from_cdr(raw)[2]
        if not self._new_step(k):
            return
        self._rotor[:] = self._rotor_in
        self._azimuth = self._azimuth_in
        self._rotor_stamp = stamp
        self._arm(k, stamp)

    # -- the step ------------------------------------------------------------------------
    def _control_step(self, k: int, stamp: int) -> None:
        # step k's own inputs where held (a backlog drained topic by topic), else the latest
        got = self._accel_ring.get(k)
        if got is None and self._accel_step < k and getattr(self, "spinner", None) is not None:
            self.spinner.drain(0)          # its accelerations may be waiting, not yet taken
            got = self._accel_ring.get(k)
        accel, accel_stamp = got if got is not None else (self._accel, self._accel_stamp)
        got = self._fus_ring.get(k) if self._fus_sub is not None else None
        fus, fus_stamp = got if got is not None else (self._fus, self._fus_stamp)
        r = self.ctrl.step(stamp * 1e-9, accel, accel_stamp * 1e-9, self._rotor,
                           self._rotor_stamp * 1e-9, fus, fus_stamp * 1e-9,
                           self._azimuth, self._applied)
        if r.azimuth_fault:
            c = self.ctrl
            counts = (c.azimuth_backward_events, c.azimuth_missing_events, c.azimuth_jump_events)
            if counts != self._az_counts:
                self._az_counts = counts
                self.get_logger().warning(
                    f"step {k}: azimuth fault, filters held and output fading (backward "
                    f"{counts[0]}, missing {counts[1]}, jumps {counts[2]} so far)")
        cmd = self._cmd
        interfaces.fill_command(cmd, k, stamp, "vibration_controller", r.u, r.saturated, r.rate_limited,
                        r.stale)
        self._publish(self.pub_cmd, cmd)
        if k % self._status_every and not (r.stale or r.nonfinite_input) \
                and r.switched_on == self._last_switched_on:
            return  # decimated status; every change of state is still published
        self._last_switched_on = r.switched_on
        st = self._status
        fill_status(st, k, stamp, self.ctrl.settings.mode, r, self.ctrl.stale_events,
                    self.ctrl.nonfinite_events)
        self._publish(self.pub_status, st)


def main(args=None):
    """Entry point of ``ros2 run vibration_controller controller_node``.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init``.

    Returns
    -------
    int
        Exit code: 0 on a stop, :data:`rsra_common.node_common.EXIT_PARAM` (2) if the node
        refuses to start (StartupError, ConfigError or GainsError: a bad parameter or file).
    """
    return run_node(ControllerNode, "vibration_controller",
                    (StartupError, ConfigError, GainsError), args)


if __name__ == "__main__":
    raise SystemExit(main())
