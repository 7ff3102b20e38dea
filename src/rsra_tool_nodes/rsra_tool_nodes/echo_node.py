"""Command echo ``rsra_echo`` (``ros2 run rsra_tool_nodes echo_node``): the benchmark's stand-in
for the vibration controller.

Answers every RotorState step k with a zero SwashplateCommand (same step and stamp) on
``/rsra/swashplate/vibration`` with source "vibration_controller" (parameter ``source``; a
test can set another one to exercise the simulator's rejection). A repeated step gets the
same answer again; older steps are ignored. Exit 0 on SIGINT/SIGTERM.

Like the controller, it takes RotorState as CDR bytes and reads only step and stamp
(:func:`rsra_common.interfaces.rotor_from_cdr`), so ``rsra bench``'s "controller node cost
over the echo" compares the same input path and measures the controller's own work.
"""
from __future__ import annotations

import signal
import sys


def main(args=None):
    """Entry point of ``ros2 run rsra_tool_nodes echo_node``: answer each RotorState with a zero command.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init`` (e.g. ``-p source:=...``).

    Returns
    -------
    int
        0 once stopped (SIGINT/SIGTERM/SIGHUP or the parent's death).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions
    from rsra_common import interfaces
    from rsra_msgs.msg import RotorState, SwashplateCommand

    stop = []
    from rsra_common.procwatch import STOP_SIGNALS, watch_parent
    for sig in STOP_SIGNALS:
        signal.signal(sig, lambda *_: stop.append(1))
    watch_parent()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("rsra_echo")
    try:
        if "use_sim_time" not in getattr(node, "_parameter_overrides", {}):
            node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        source = node.declare_parameter("source", "vibration_controller").value
        pub = node.create_publisher(SwashplateCommand, interfaces.CMD_VIBRATION, interfaces.qos("data"))
        out = SwashplateCommand()
        interfaces.fill_command(out, 0, 0, source, [0.0, 0.0, 0.0, 0.0])
        last = [-1]
        import numpy as np
        from rsra_common.cdr import CdrError
        scratch = np.zeros(6)
        stamp_msg = out.header.stamp

        def on_rotor(raw):
            try:
                step, stamp = interfaces.rotor_from_cdr(raw, scratch, strict=False)
            except CdrError as exc:
                node.get_logger().error(f"refused a RotorState: {exc}")
                return
            if step < last[0]:
                return
            last[0] = step
            stamp_msg.sec, stamp_msg.nanosec = divmod(stamp, 1_000_000_000)
            out.step = step
            pub.publish(out)

        sub = node.create_subscription(RotorState, interfaces.ROTOR_STATE, on_rotor, interfaces.qos("data"),
                                       raw=True)
        node.get_logger().info("ready")
        from rsra_common.fastspin import SubscriptionSpinner
        ex = SingleThreadedExecutor(context=node.context)
        ex.add_node(node)
        fast = SubscriptionSpinner(node, [sub], ex)
        n = 0
        while not stop:
            got = fast.spin_once(0.1)
            n += got
            if not got or n >= 200:     # idle or every 200 steps: parameter services etc.
                n = 0
                ex.spin_once(timeout_sec=0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
