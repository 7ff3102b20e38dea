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
    """Wait on a fixed set of rclpy subscriptions and run their callbacks.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that owns the subscriptions (its context makes the wait set).
    subscriptions : iterable of rclpy.subscription.Subscription
        The subscriptions to wait on, in the order :meth:`drain` indexes them.
    fallback_executor : rclpy.executors.Executor, optional
        Spun instead when rclpy's pybind wait set cannot be built.

    Raises
    ------
    Exception
        Whatever rclpy's pybind layer raised while building the wait set, when no
        ``fallback_executor`` is given.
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
        """Wait for messages, take every ready one and run its subscription's callback.

        Parameters
        ----------
        timeout_sec : float
            Longest wait [s]; negative waits forever.

        Returns
        -------
        int
            The number of callbacks run (0 on a timeout, and always 0 on the fallback
            executor, whose callbacks are not counted).
        """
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
        """Take every message waiting on one subscription now (no wait) and run its callback.

        For a callback that needs another topic's message of the same step before it acts:
        one topic's backlog is drained before the next one's.

        Parameters
        ----------
        index : int
            Position of the subscription in the ``subscriptions`` given at construction.

        Returns
        -------
        int
            The number of messages taken (0 when the pybind wait set is unavailable).

        Raises
        ------
        IndexError
            If ``index`` is not a position of ``subscriptions``.
        """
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
