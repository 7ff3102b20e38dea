"""What every vibration-controller node (FS-LQR ``controller_node``, ``hhc_node``) shares.

* :class:`StepTriggered` -- the step trigger: a RotorState for step k triggers control step k.
  In lockstep the node waits a short wall-clock grace (``lockstep_grace_s``) for the step's
  other inputs; if they never come, the step runs on the last valid data and the stamp-based
  watchdog decides. In real time it steps at once with the latest data. A repeated step gets
  the same command again (computed once), an older one is ignored, and a newer step
  overtaking a waiting one runs the waiting one first on its own data.
* :func:`declare_dynamic`, :func:`declare_clock` and :func:`parameter_changes` -- the
  parameters both nodes read the same way (dynamic typing, validated by name).
* :class:`Refusals` -- the count-and-log of messages the CDR reader refuses.
* :class:`StepRing` -- the last inputs by step, so control step k runs on step k's data even
  when a backlog arrives at once (after a stall of the node, see docs/notes/stalls.md).
* :func:`fill_status` -- the ControllerStatus fill from a step result.
* :func:`run_node` -- the main loop (stop signals, parent watch, lean spin with periodic
  service spin, refusal to start).
"""
from __future__ import annotations

import array
import sys
import time
from typing import Any

from rsra_common.node_common import EXIT_PARAM, install_stop_handlers

__all__ = ["StartupError", "StepTriggered", "Refusals", "StepRing", "declare_dynamic",
           "declare_clock",
           "parameter_changes", "fill_status", "run_node"]

CLOCK_MODES = ("lockstep", "realtime")
#: Real time: a wall-clock gap between two step triggers longer than this is an input outage
#: (a pulled link; longer than the 100-ms stalls the loop rides out, docs/notes/stalls.md).
OUTAGE_AFTER_S = 0.2


class StartupError(Exception):
    """A parameter is malformed; the message names it."""


def declare_dynamic(node, name: str, default):
    """Declare parameter ``name`` with dynamic typing and return its value.

    The values are validated (and named) by the node's own checks, so ``-p
    switch_on_time_s:=2`` (an integer) is as good as 2.0.

    Parameters
    ----------
    node : rclpy.node.Node
    name : str
        Parameter name.
    default : object
        Value when not overridden; its type is not enforced.

    Returns
    -------
    object
        The value; a tuple or ``array.array`` (an array parameter) as a list.
    """
    from rcl_interfaces.msg import ParameterDescriptor
    value = node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
    return list(value) if isinstance(value, (tuple, array.array)) else value


def declare_clock(node) -> tuple[str, float, int]:
    """Declare and check ``step_rate_hz``, ``clock_mode``, ``lockstep_grace_s``, ``outage_after_s``.

    Parameters
    ----------
    node : rclpy.node.Node
        Gets ``_outage_s`` [s] set to ``outage_after_s``.

    Returns
    -------
    clock_mode : str
        ``"lockstep"`` or ``"realtime"``.
    grace_s : float
        Lockstep grace [s].
    period_ns : int
        Step period [ns] (:func:`rsra_common.interfaces.period_ns`).

    Raises
    ------
    StartupError
        Naming the parameter: ``outage_after_s`` not a number in (0, 60], ``clock_mode`` not
        one of the two, ``lockstep_grace_s`` not in (0, 10], or ``step_rate_hz`` not a rate
        with a whole-nanosecond period.
    """
    from rsra_common import interfaces
    rate = declare_dynamic(node, "step_rate_hz", 500.0)
    clock_mode = declare_dynamic(node, "clock_mode", "lockstep")
    grace_s = declare_dynamic(node, "lockstep_grace_s", 0.05)
    outage_s = declare_dynamic(node, "outage_after_s", OUTAGE_AFTER_S)
    if isinstance(outage_s, bool) or not (isinstance(outage_s, (int, float)) and
                                          0.0 < outage_s <= 60.0):
        raise StartupError(f"outage_after_s: must be in (0, 60] s, got {outage_s!r}")
    node._outage_s = float(outage_s)
    if clock_mode not in CLOCK_MODES:
        raise StartupError(f"clock_mode: must be lockstep or realtime, got {clock_mode!r}")
    if not (isinstance(grace_s, (int, float)) and 0.0 < grace_s <= 10.0):
        raise StartupError(f"lockstep_grace_s: must be in (0, 10] s, got {grace_s!r}")
    try:
        period_ns = interfaces.period_ns(float(rate))
    except (ValueError, TypeError) as exc:
        raise StartupError(f"step_rate_hz: {exc}") from None
    return clock_mode, grace_s, period_ns


def declare_command_subscribers(node) -> int:
    """``command_subscribers``: the matched subscribers the node's command topic needs before
    it answers its first step (0 = none). ``rsra run`` and the launch file set 2 when
    recording (the simulator and the recorder): DDS matches each side on its own, so a
    recorder that has matched this node can still miss its first commands until this node's
    publisher has matched the recorder. The simulator repeats step 0 until answered; in real
    time the steps before the match are simply not answered."""
    n = declare_dynamic(node, "command_subscribers", 0)
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= 16:
        raise StartupError(f"command_subscribers: must be an integer in [0, 16], got {n!r}")
    return n


def parameter_changes(params, startup_keys, runtime_keys):
    """The run-time parameters of a set-parameters request, or its refusal.

    Parameters
    ----------
    params : iterable of rclpy.parameter.Parameter
        The request's parameters.
    startup_keys, runtime_keys : container of str
        Names fixed at start-up, and names that may change at run time (others are ignored).

    Returns
    -------
    dict or rcl_interfaces.msg.SetParametersResult
        ``{name: value}`` (arrays as lists), or an unsuccessful result naming the first
        start-up parameter the request touches.
    """
    from rcl_interfaces.msg import SetParametersResult
    changes = {}
    for prm in params:
        if prm.name in startup_keys:
            return SetParametersResult(successful=False,
                                       reason=f"{prm.name} is fixed at start-up")
        if prm.name in runtime_keys:
            v = prm.value
            changes[prm.name] = list(v) if isinstance(v, (tuple, array.array)) else v
    return changes


def changed_settings(params, startup_keys, runtime_keys, current: dict, parse):
    """A set-parameters request applied to ``current`` (the settings as a dict) and parsed by
    ``parse(dict) -> settings``: ``(settings, changes)``, or ``(result, {})`` with the
    ``SetParametersResult`` to return at once (a start-up key, nothing run-time to change,
    or a ``ConfigError`` from ``parse``, whose message is the reason)."""
    from rcl_interfaces.msg import SetParametersResult
    from rsra_common.config import ConfigError
    changes = parameter_changes(params, startup_keys, runtime_keys)
    if isinstance(changes, SetParametersResult):
        return changes, {}
    if not changes:
        return SetParametersResult(successful=True), {}
    try:
        return parse({**current, **changes}), changes
    except ConfigError as exc:
        return SetParametersResult(successful=False, reason=str(exc)), {}


class StepTriggered:
    """Mixin of an rclpy Node: the step trigger (see module docstring).

    The node sets ``_clock_mode``, ``_grace_s``, ``pub_cmd``, ``_cmd`` (the last command,
    republished for a repeated step), ``spinner`` (from ``make_spinner``) and ``_refuse``
    (:class:`Refusals`), and defines :meth:`_inputs_complete` and :meth:`_control_step`. Its
    RotorState callback calls :meth:`_new_step`, stores the step's rotor data, then
    :meth:`_arm`; its other input callbacks run a waiting step once
    ``_inputs_complete(self._pending[0])``.
    """

    _clock_mode: str
    _grace_s: float
    pub_cmd: Any
    _cmd: Any
    spinner: Any
    _refuse: Refusals
    _pending: tuple[int, int] | None = None   # (step, stamp_ns) waiting for its other inputs
    _last_step = -1                            # the last step run
    _grace_deadline: float | None = None       # monotonic [s] until which _pending waits
    _cmd_subscribers = 0                       # subscribers needed before the first answer
    _held_logged = False
    publish_failures = 0                       # publications the middleware refused
    _publish_fail_logged = -1e9

    def _publish(self, pub, msg) -> None:
        """``pub.publish(msg)``; a refusal (rclpy's RCLError, a RuntimeError: Fast DDS gives
        up on a reliable write whose history stayed full past its blocking time, seen under
        a CPU hog) loses that message, counted and logged, instead of killing the node (the
        run's completeness counts what did not reach the bag)."""
        try:
            pub.publish(msg)
        except RuntimeError as exc:
            self.publish_failures += 1
            now = time.monotonic()
            if now - self._publish_fail_logged > 1.0:
                self._publish_fail_logged = now
                self.get_logger().warning(  # type: ignore[attr-defined]  # the rclpy Node
                    f"{pub.topic_name}: publish refused ({exc}); {self.publish_failures} "
                    "refused so far")

    @property
    def refused_messages(self) -> int:
        """Messages the CDR reader refused so far."""
        return self._refuse.count

    def _inputs_complete(self, k: int) -> bool:
        raise NotImplementedError

    def _control_step(self, k: int, stamp: int) -> None:
        """Run control step k (stamp [ns]) and publish its command (into ``_cmd``)."""
        raise NotImplementedError

    def _new_step(self, k: int) -> bool:
        """Whether RotorState step ``k`` starts a new step; answers repeats, runs an overtaken
        pending step."""
        p = self._pending
        if p is not None and k == p[0]:
            return False  # a repeat of the step still waiting for its other inputs
        if k <= self._last_step:
            if k == self._last_step:
                # The simulator repeats a step (step 0 during discovery) until every source
                # answered it: give the same answer again, computed once.
                self._publish(self.pub_cmd, self._cmd)
            return False
        if self._last_step < 0 and p is None and self._cmd_subscribers and \
                self.pub_cmd.get_subscription_count() < self._cmd_subscribers:
            if not self._held_logged:
                self._held_logged = True
                self.get_logger().info(  # type: ignore[attr-defined]  # the rclpy Node
                    f"holding step {k}: the command topic has "
                    f"{self.pub_cmd.get_subscription_count()} of {self._cmd_subscribers} "
                    f"subscribers")
            return False
        if p is not None:
            # A newer step overtook the one still waiting: run that one on its own data.
            self._run_pending()
        return True

    _outage_s = OUTAGE_AFTER_S
    _last_trigger_wall: float | None = None
    outage_events = 0

    def _watch_outage(self) -> None:
        """Real time: the watchdog of a step-triggered node whose triggers stopped. No step
        runs while nothing arrives, so the outage is seen when the first trigger after it
        does (a pulled link's backlog, delivered after link-up): the output is taken as
        faded out and fades back in (the law keeps its state and re-locks)."""
        now = time.monotonic()
        last, self._last_trigger_wall = self._last_trigger_wall, now
        if last is not None and now - last > self._outage_s:
            self.outage_events += 1
            self.ctrl.supervisor.outage()   # type: ignore[attr-defined]  # the node's core
            self.get_logger().warn(  # type: ignore[attr-defined]  # the rclpy Node
                f"input outage: no step for {now - last:.2f} s (> outage_after_s "
                f"{self._outage_s:g}); output faded, fading back in")

    def _arm(self, k: int, stamp: int) -> None:
        """Step k is triggered: run it now (real time, or inputs complete) or start its grace."""
        if self._clock_mode == "realtime":
            self._watch_outage()
        self._pending = (k, stamp)
        if self._clock_mode == "realtime" or self._inputs_complete(k):
            self._run_pending()
        else:
            self._grace_deadline = time.monotonic() + self._grace_s

    def spin_once(self, timeout_s: float) -> None:
        """Take in messages for up to ``timeout_s``; run a pending step whose grace expired.

        Parameters
        ----------
        timeout_s : float
            Longest wait [s]; shortened to the pending step's grace deadline.
        """
        if self._pending is not None and self._grace_deadline is not None:
            timeout_s = max(0.0, min(timeout_s, self._grace_deadline - time.monotonic()))
        self.spinner.spin_once(timeout_s)
        if self._pending is not None and self._grace_deadline is not None \
                and time.monotonic() >= self._grace_deadline:
            self._run_pending()

    def _run_pending(self) -> None:
        p = self._pending
        if p is None:
            return
        k, stamp = p
        self._pending = None
        self._grace_deadline = None
        self._last_step = k
        self._control_step(k, stamp)


class StepRing:
    """The last ``depth`` inputs of one topic by step: ``put(step, stamp_ns, values)``,
    ``get(k)`` -> ``(values, stamp_ns)`` of step k, or None if it is not held.

    Why: after a stall the node's subscriptions hold a backlog of every topic, and its lean
    spinner drains one topic before the next, so by the time RotorState step k triggers
    control step k the newest accelerations are those of the backlog's last step. Run on
    those, the N/rev filters (undamped resonators) would integrate 15 steps of the wrong input
    for a 30-ms stall; run on step k's own, the backlog is worked off as the steps happened.
    ``depth`` covers the subscriptions' queue depth (keep-last 100).
    """

    def __init__(self, width: int, depth: int = 128):
        import numpy as np
        self.depth = int(depth)
        self.values = np.zeros((self.depth, int(width)))
        self.steps = [-1] * self.depth
        self.stamps = [0] * self.depth

    def put(self, step: int, stamp_ns: int, values) -> None:
        """Hold the inputs of step ``step`` (overwrites step ``step - depth``).

        Parameters
        ----------
        step : int
        stamp_ns : int
            Stamp of the inputs [ns].
        values : array_like, shape (width,)
        """
        i = step % self.depth
        self.values[i] = values
        self.steps[i] = step
        self.stamps[i] = stamp_ns

    def get(self, k: int):
        """The inputs of step ``k`` if held.

        Parameters
        ----------
        k : int

        Returns
        -------
        tuple of (ndarray, int) or None
            ``(values, stamp_ns)`` (``values`` a view into the ring), or None if step ``k`` is
            not held (never put, or overwritten).
        """
        i = k % self.depth
        if self.steps[i] != k:
            return None
        return self.values[i], self.stamps[i]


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
    """Fill an ``rsra_msgs/ControllerStatus`` from a controller's step result, in place.

    Parameters
    ----------
    st : rsra_msgs.msg.ControllerStatus
    step : int
    stamp_ns : int
        Header stamp [ns] (empty frame id).
    mode : str
        Feedback mode.
    r : step result
        Its ``switched_on``, ``fade``, ``filter_states`` (float64 ndarray), ``saturated``,
        ``rate_limited``, ``stale``, ``nonfinite_input`` and ``compute_time_us`` are copied.
    stale_events, nonfinite_events : int
        Counts so far.
    """
    from rsra_common import interfaces
    interfaces.fill_header(st, stamp_ns)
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


def run_node(make_node, name: str, refuse_start: tuple, args=None,
             exit_bad_parameter: int = EXIT_PARAM) -> int:
    """Run a controller node until SIGINT/SIGTERM/SIGHUP or its parent's death.

    The node's ``make_spinner(executor)`` builds its lean wait set and ``spin_once(timeout_s)``
    runs it (20-ms slices); parameter services and the sim-time clock are served between them,
    every 20 ms. At exit the node's ``refused_messages`` are logged, the node destroyed and
    rclpy shut down.

    Parameters
    ----------
    make_node : callable
        ``make_node()`` -> the node (called after ``rclpy.init``).
    name : str
        Name in the refusal message.
    refuse_start : tuple of exception types
        Exceptions from ``make_node`` (or the loop) that are start-up refusals: message
        ``[name] refused to start: ...`` on stderr.
    args : list of str, optional
        ROS arguments for ``rclpy.init``.
    exit_bad_parameter : int
        Exit code of a start-up refusal.

    Returns
    -------
    int
        0 on a stop (signal, KeyboardInterrupt, external shutdown), ``exit_bad_parameter`` on a
        refusal. Other exceptions propagate.
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    stop = install_stop_handlers()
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
