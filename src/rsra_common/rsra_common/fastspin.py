"""A lean wait-and-take loop for the per-step hot path of the node shells.

rclpy's executors rebuild a wait set of every entity of the node (parameter services,
events, guard conditions...) on each ``spin_once``: a few hundred microseconds per call
in Python, which dominated the lockstep step time (measured: ~0.8 ms per spin_once in the
simulator, see the rsra_sim node notes). :class:`SubscriptionSpinner` waits on just the given
subscriptions with one preallocated rcl wait set and drains every ready one, calling the
subscription's own callback, so it composes with an executor: call the executor's
``spin_once(0)`` now and then to serve parameter services.

Uses rclpy's pybind layer (``rclpy.impl.implementation_singleton.rclpy_implementation``),
the same calls the executor makes; if that API changes, :meth:`spin_once` falls back to the
executor (correct, only slower).
"""
from __future__ import annotations

__all__ = ["SubscriptionSpinner"]


class SubscriptionSpinner:
    """Wait on ``subscriptions`` (rclpy Subscription objects) and run their callbacks.

    ``fallback_executor``: used instead if the pybind wait set is unavailable.
    """

    def __init__(self, node, subscriptions, fallback_executor=None):
        self._subs = list(subscriptions)
        self._fallback = fallback_executor
        self._ws = None
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
            self._ws = _rclpy.WaitSet(len(self._subs), 0, 0, 0, 0, 0, node.context.handle)
            self._entries = [(s.handle, s.handle.pointer, s.msg_type, s.raw, s.callback)
                             for s in self._subs]
        except Exception:      # pragma: no cover - rclpy internals differ
            self._ws = None
            if fallback_executor is None:
                raise

    def spin_once(self, timeout_sec: float) -> int:
        """Wait up to ``timeout_sec`` (<0: forever) for messages; run callbacks; return count."""
        ws = self._ws
        if ws is None:
            self._fallback.spin_once(timeout_sec=max(timeout_sec, 0.0))
            return 0
        ws.clear_entities()
        entries = self._entries
        for e in entries:
            ws.add_subscription(e[0])
        ws.wait(int(timeout_sec * 1e9) if timeout_sec >= 0 else -1)
        ready = ws.get_ready_entities("subscription")
        if not ready:
            return 0
        n = 0
        for handle, ptr, msg_type, raw, cb in entries:
            if ptr in ready:
                while True:
                    got = handle.take_message(msg_type, raw)
                    if got is None:
                        break
                    cb(got[0])
                    n += 1
        return n

    def drain(self, index: int) -> int:
        """Take every message waiting on subscription ``index`` now (no wait) and run its
        callback; return the count (0 without the pybind wait set).

        For a callback that needs another topic's message of the same step before it acts
        (one topic's backlog is drained before the next's)."""
        if self._ws is None:
            return 0
        handle, _ptr, msg_type, raw, cb = self._entries[index]
        n = 0
        while True:
            got = handle.take_message(msg_type, raw)
            if got is None:
                return n
            cb(got[0])
            n += 1
