"""Bare rclpy ping-pong between two processes: the middleware baseline of ``rsra bench``.

``python -m rsra_tool_nodes.pingpong pong`` echoes ``/rsra_bench/ping`` to
``/rsra_bench/pong``; ``python -m rsra_tool_nodes.pingpong ping --count N`` sends N
round trips, one at a time (the lockstep pattern), and prints a JSON line
``{"round_trips_per_s": ..., "rtt_p50_us": ..., "rtt_p99_us": ...}``.
The messages are ``rsra_msgs/FuselageAccel``, the same size class the graph uses.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time

import numpy as np


def _executor():
    # The executor the nodes use (rclpy's EventsExecutor did not deliver here).
    from rclpy.executors import SingleThreadedExecutor
    return SingleThreadedExecutor()


def pong() -> int:
    """Echo ``/rsra_bench/ping`` to ``/rsra_bench/pong`` until SIGINT/SIGTERM/SIGHUP or the parent's death.

    Returns
    -------
    int
        0.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rsra_msgs.msg import FuselageAccel
    from rsra_common.interfaces import qos
    from rsra_common.procwatch import watch_parent

    def _stop(*_):
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, _stop)
    signal.signal(signal.SIGHUP, _stop)
    watch_parent()
    rclpy.init()
    node = Node("rsra_pong")
    pub = node.create_publisher(FuselageAccel, "/rsra_bench/pong", qos("data"))
    node.create_subscription(FuselageAccel, "/rsra_bench/ping", pub.publish, qos("data"))
    node.get_logger().info("ready")
    ex = _executor()
    ex.add_node(node)
    try:
        ex.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def ping(count: int, warmup: int = 200, discovery_timeout_s: float = 20.0) -> dict:
    """Time ``count`` FuselageAccel round trips through a running :func:`pong`, one at a time.

    Parameters
    ----------
    count : int
        Timed round trips (>= 1).
    warmup : int
        Untimed round trips first.
    discovery_timeout_s : float
        Bound on matching the pong both ways and on its first answer [s].

    Returns
    -------
    dict
        ``round_trips_per_s``, ``rtt_p50_us``, ``rtt_p99_us``, ``count``.

    Raises
    ------
    RuntimeError
        If the pong is not discovered or does not answer in time, or a round trip takes over
        5 s (lost).
    """
    import rclpy
    from rclpy.node import Node
    from rsra_msgs.msg import FuselageAccel
    from rsra_common.interfaces import qos
    rclpy.init()
    node = Node("rsra_ping")
    pub = node.create_publisher(FuselageAccel, "/rsra_bench/ping", qos("data"))
    got = []
    sub = node.create_subscription(FuselageAccel, "/rsra_bench/pong",
                                   lambda m: got.append(m.step), qos("data"))
    ex = _executor()
    ex.add_node(node)
    msg = FuselageAccel()
    deadline = time.monotonic() + discovery_timeout_s
    # Wait until the echo path is matched both ways (not a sleep).
    while pub.get_subscription_count() < 1 or sub.get_publisher_count() < 1:
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            raise RuntimeError("pong not discovered")
    # Matching is not symmetric in time: retry the first message until it comes back.
    msg.step = -1 & 0xFFFFFFFF
    while not got:
        pub.publish(msg)
        ex.spin_once(timeout_sec=0.2)
        if time.monotonic() > deadline:
            raise RuntimeError("pong does not answer")
    rtts = np.empty(count)
    for i in range(warmup + count):
        msg.step = i
        t0 = time.perf_counter()
        pub.publish(msg)
        while not got or got[-1] != i:
            ex.spin_once(timeout_sec=1.0)
            if time.perf_counter() - t0 > 5.0:
                raise RuntimeError(f"round trip {i} lost")
        if i >= warmup:
            rtts[i - warmup] = time.perf_counter() - t0
    node.destroy_node()
    rclpy.try_shutdown()
    total = rtts.sum()
    return {"round_trips_per_s": count / total, "rtt_p50_us": float(np.median(rtts) * 1e6),
            "rtt_p99_us": float(np.percentile(rtts, 99) * 1e6), "count": count}


def main(argv=None) -> int:
    """``python -m rsra_tool_nodes.pingpong {ping,pong} [--count N]``.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 (``ping`` prints its JSON line first).

    Raises
    ------
    SystemExit
        From argparse, for a bad command line (2).
    RuntimeError
        From :func:`ping`.
    """
    ap = argparse.ArgumentParser(prog="python -m rsra_tool_nodes.pingpong")
    ap.add_argument("role", choices=("ping", "pong"))
    ap.add_argument("--count", type=int, default=5000)
    a = ap.parse_args(argv)
    if a.role == "pong":
        return pong()
    print(json.dumps(ping(a.count)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
