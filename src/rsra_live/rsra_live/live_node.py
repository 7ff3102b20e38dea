"""Live view node ``rsra_live`` (``ros2 run rsra_live live_node``): the run on a Foxglove WebSocket.

For a graph without the rsra recorder (``rsra run --live`` and ``live:=true`` host the
live view inside the recorder instead: :mod:`rsra_live.attach`). Subscribes to the run's
topics as raw CDR with the best-effort ``interfaces.qos("view")``
profile, so no simulator or peer ever waits for it: the derived channels' inputs
(``server.DERIVED_INPUTS``) all the time, the display-only topics (``server.ON_DEMAND``) only
while a WebSocket client is subscribed to them (checked whenever the loop is idle or every
500 messages),
and hands each message to :class:`rsra_tools.live.server.LiveServer` without blocking (a
full queue drops the message and counts it). The server streams the topics with their ROS 2
schemas plus the derived N/rev channels, and serves the dashboard page.

Parameters: those of :mod:`rsra_live.attach` without a prefix (``port`` defaults to 8765
here); ``nice`` (default 10) applies to the whole node, so on a busy machine the lockstep
loop's nodes get the CPU first and the viewer loses samples (counted) instead.

Exit 0 on SIGINT/SIGTERM (the counters are logged), 2 on a bad parameter or a port in use.
"""
from __future__ import annotations

import os
import sys


def _cpu_s() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def main(args=None):
    """Run the ``rsra_live`` node until SIGINT/SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init`` (default: the process's).

    Returns
    -------
    int
        0 after a stop signal; 2 on a bad parameter (``port`` 0 included) or a port in use
        (logged, not raised).
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions
    from rsra_common import interfaces
    from rsra_common.fastspin import SubscriptionSpinner
    from rsra_common.node_common import ParamError, install_stop_handlers
    from rsra_tools.live.server import DERIVED_INPUTS, STREAMED, PortInUse
    import rsra_msgs.msg as M

    from .attach import LiveAttachment, declare_live

    stop = install_stop_handlers()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = Node("rsra_live")
    lg = node.get_logger()
    live = None
    code = 0
    cpu_ready = 0.0
    try:
        cfg = declare_live(node)
        if cfg is None:
            raise ParamError("port", "0 leaves the live view off: give the node a port")
        os.nice(max(cfg["nice"] - os.nice(0), 0))
        live = LiveAttachment(node, cfg)

        def subscribe(topic):
            cls = getattr(M, STREAMED[topic].rsplit("/", 1)[1])
            return node.create_subscription(cls, topic, (lambda raw, t=topic: live.offer(t, raw)),
                                            interfaces.qos("view"), raw=True)
        subs = [subscribe(t) for t in DERIVED_INPUTS]
        shown: dict = {}      # display-only topics taken from DDS while a client wants them
        cpu_ready = _cpu_s()
        lg.info("ready")
        ex = SingleThreadedExecutor(context=node.context)
        ex.add_node(node)
        fast = SubscriptionSpinner(node, subs, ex)
        n = 0
        while not stop.set:
            got = fast.spin_once(0.1)
            n += got
            if not got or n >= 500:
                n = 0
                ex.spin_once(timeout_sec=0)
                want = live.poll()
                if want != set(shown):
                    for t in set(shown) - want:
                        node.destroy_subscription(shown.pop(t))
                    for t in want - set(shown):
                        shown[t] = subscribe(t)
                    fast = SubscriptionSpinner(node, subs + list(shown.values()), ex)
    except (ParamError, PortInUse) as exc:
        lg.error(f"live: {exc}")
        code = 2
    finally:
        if live is not None:
            live.close(f"; node CPU {cpu_ready:.2f} s to start, {_cpu_s() - cpu_ready:.2f} s "
                       "serving")
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
