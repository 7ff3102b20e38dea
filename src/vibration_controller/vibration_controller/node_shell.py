"""What every vibration-controller node (FS-LQR ``controller_node``, ``hhc_node``) shares: the
main loop (stop signals, parent watch, lean spin with periodic service spin, refusal to start),
the count-and-log of messages the CDR reader refuses, and the status message fill.
"""
from __future__ import annotations

import array
import signal
import sys
import time

__all__ = ["Refusals", "fill_status", "run_node"]


class Refusals:
    """Messages refused by the CDR reader: counted, logged at most once a second."""

    def __init__(self, logger):
        self.count = 0
        self._logger = logger
        self._last_log = -1e9

    def __call__(self, topic: str, exc: Exception) -> None:
        self.count += 1
        now = time.monotonic()
        if now - self._last_log >= 1.0:
            self._last_log = now
            self._logger.error(f"refused a message on {topic}: {exc} "
                               f"(refused_messages={self.count})")


def fill_status(st, step: int, stamp_ns: int, mode: str, r, stale_events: int,
                nonfinite_events: int) -> None:
    """``rsra_msgs/ControllerStatus`` from a controller's step result ``r``."""
    from rsra_common import interfaces as io
    io.fill_header(st, stamp_ns)
    st.step = step
    st.mode = mode
    st.enabled = r.switched_on
    st.fade = float(r.fade)
    st.filter_states = array.array("d", r.filter_states.tobytes())  # the setter's fast path
    st.saturated = r.saturated
    st.rate_limited = r.rate_limited
    st.stale = r.stale
    st.nonfinite_input = r.nonfinite_input
    st.stale_events = stale_events
    st.nonfinite_events = nonfinite_events
    st.compute_time_us = float(r.compute_time_us)


class _StopFlag:
    set = False

    def __call__(self, signum, frame):
        from rsra_common.procwatch import ignore_stop_signals
        self.set = True
        ignore_stop_signals()   # a repeat (launch after the terminal) must not kill the exit


def run_node(make_node, name: str, refuse_start: tuple, args=None,
             exit_bad_parameter: int = 2) -> int:
    """Run a controller node until SIGINT/SIGTERM/SIGHUP or its parent's death.

    ``make_node()`` builds the node (exceptions in ``refuse_start`` are start-up refusals:
    message on stderr, exit ``exit_bad_parameter``); the node's ``make_spinner(executor)``
    builds its lean wait set and ``spin_once(timeout_s)`` runs it. Parameter services and the
    sim-time clock are served between bursts, every 20 ms.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rsra_common.procwatch import STOP_SIGNALS, watch_parent
    stop = _StopFlag()
    for sig in STOP_SIGNALS:
        signal.signal(sig, stop)
    watch_parent()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    code = 0
    try:
        node = make_node()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        node.make_spinner(executor)
        next_service = 0.0
        while not stop.set:
            node.spin_once(0.02)
            now = time.monotonic()
            if now >= next_service:  # parameters, sim-time clock: every 20 ms is plenty
                executor.spin_once(timeout_sec=0)
                next_service = now + 0.02
    except refuse_start as exc:
        print(f"[{name}] refused to start: {exc}", file=sys.stderr)
        code = exit_bad_parameter
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            refused = getattr(node, "refused_messages", 0)
            if refused:
                node.get_logger().warning(f"refused_messages={refused} at exit")
            node.destroy_node()
        rclpy.try_shutdown()
    return code
