"""Stability augmentation system node ``rsra_sas`` (``ros2 run rsra_sim sas_node``).

Purely reactive: for each FuselageState (one per simulator step) it runs
:class:`rsra_sim.sas.Sas` (gains and roll-rate low-pass from the ``sas`` section of the
simulator file, discretised at the simulator's step rate) and publishes a SwashplateCommand
on ``/rsra/swashplate/sas`` with source "sas" and the same step and stamp. Works in both
clock modes. A repeated step (the simulator republishes step 0 during startup) gets the same
command again without advancing the filter; older steps are ignored.

Parameters: ``simulator_file`` (default: installed config/simulator.yaml), ``step_rate_hz``
(0 = the file's), ``overrides_yaml`` (YAML mapping merged into the file, as the simulator's),
``command_subscribers`` (default 0: the matched subscribers the command topic needs before
the first answer; ``rsra run`` and the launch file set 2 when recording), ``use_sim_time``
(default true). Exit 2 on a bad parameter, 0 on SIGINT/SIGTERM.
"""
from __future__ import annotations

import sys

from rsra_common.node_common import (EXIT_PARAM, ParamError, config_path, declare,
                                     install_stop_handlers)

from .node_params import load_settings_param


class SasNode:
    """The SAS as a node: each new FuselageState step answered on the SAS command topic.

    Parameters
    ----------
    stop : stop flag
        From ``install_stop_handlers``; :meth:`spin` returns once it is set.

    Raises
    ------
    ParamError
        If a node parameter or the simulator settings it names is refused.
    """

    def __init__(self, stop):
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rsra_common import interfaces
        from rsra_msgs.msg import FuselageState, SwashplateCommand
        from .sas import Sas
        self._stop = stop
        n = self.node = Node("rsra_sas")
        if "use_sim_time" not in getattr(n, "_parameter_overrides", {}):
            n.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        sim_file = declare(n, "simulator_file", "") or config_path("simulator.yaml")
        rate = declare(n, "step_rate_hz", 0.0, minimum=0.0, maximum=20000.0)
        ov_text = declare(n, "overrides_yaml", "")
        # subscribers the command topic needs before the first answer (see the controller's
        # node_shell.declare_command_subscribers: 2 when a recorder records the run)
        self.cmd_subscribers = declare(n, "command_subscribers", 0, minimum=0, maximum=16)
        settings = load_settings_param(sim_file, ov_text, rate)
        self.sas = Sas(settings.sas, settings.dt)
        # "stream": a recorder that stalls up to 1000 steps loses none of the commands
        self.pub = n.create_publisher(SwashplateCommand, interfaces.CMD_SAS, interfaces.qos("stream"))
        self.sub = n.create_subscription(FuselageState, interfaces.FUSELAGE_STATE, self._on_state,
                                         interfaces.qos("data"))
        self.out = SwashplateCommand()
        interfaces.fill_header(self.out, 0, "swashplate")
        self.out.source = "sas"
        self.last_step = -1
        self.log = n.get_logger()
        self.log.info(f"ready (SAS {'on' if settings.sas.enabled else 'off'}, "
                      f"{settings.step_rate_hz:g} Hz)")

    def _on_state(self, m):
        step = m.step
        out = self.out
        if self.last_step < 0 and self.cmd_subscribers and \
                self.pub.get_subscription_count() < self.cmd_subscribers:
            return                         # the simulator repeats step 0 until answered
        if step <= self.last_step:
            if step == self.last_step:
                self._publish(out)         # a repeat: same answer, filter not advanced
            return
        self.last_step = step
        u = self.sas.command(m.p, m.q, m.r, m.phi, m.theta, m.w)
        out.header.stamp = m.header.stamp
        out.step = step
        out.b1s, out.theta_c, out.a1s, out.theta_tr = u.tolist()
        self._publish(out)

    publish_failures = 0

    def _publish(self, out) -> None:
        """Publish; a refusal (rclpy's RCLError, a RuntimeError: a reliable write that got no
        history slot within its blocking time, seen under a CPU hog) loses that command,
        counted and logged, instead of ending the SAS (the run's completeness counts it)."""
        try:
            self.pub.publish(out)
        except RuntimeError as exc:
            self.publish_failures += 1
            if self.publish_failures in (1, 10, 100, 1000):
                self.log.warning(f"publish refused ({exc}); {self.publish_failures} so far")

    def spin(self):
        """Spin until the stop flag is set (subscription fast path, services every 200 steps)."""
        from rclpy.executors import SingleThreadedExecutor
        from rsra_common.fastspin import SubscriptionSpinner
        ex = SingleThreadedExecutor(context=self.node.context)
        ex.add_node(self.node)
        fast = SubscriptionSpinner(self.node, [self.sub], ex)
        n = 0
        while not self._stop.set:
            got = fast.spin_once(0.1)
            n += got
            if not got or n >= 200:     # idle or every 200 steps: parameter services etc.
                n = 0
                ex.spin_once(timeout_sec=0)


def main(args=None):
    """Entry point of ``rsra_sas``: build the node, spin it, shut rclpy down.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init``.

    Returns
    -------
    int
        ``EXIT_PARAM`` if a parameter is refused, else 0.
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    stop = install_stop_handlers()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        try:
            node = SasNode(stop)
        except ParamError as exc:
            rclpy.logging.get_logger("rsra_sas").error(f"refusing to start: {exc}")
            return EXIT_PARAM
        node.spin()
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            node.node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
