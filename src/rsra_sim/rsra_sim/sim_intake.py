"""The simulator's command intake: the sources' SwashplateCommands, checked and collected.

One subscription per command topic of :data:`rsra_common.interfaces.SOURCES`. A command is
rejected and counted (``rejected``; logged at most once a second) when its ``source`` is not
its topic's, when its step or stamp is from the future (past :attr:`CommandIntake.k`), or when
a value is non-finite (that one is still handed on: the actuation refuses it and decays the
source). Older steps are ignored.

Lockstep: :attr:`~CommandIntake.k` is the step being waited for; the first command of each
waited-for source decrements :attr:`~CommandIntake.need`, repeats are ignored, and
:attr:`~CommandIntake.cmds` holds this step's commands. A source whose publisher vanished is
no longer waited for until a publisher reappears. Real time: :attr:`~CommandIntake.k` is the
last published step, and :attr:`~CommandIntake.cmds` the latest command of each source since
the tick (the loop swaps in a fresh dict each tick), :attr:`~CommandIntake.steps` the step
each answers and, with a link model, :attr:`~CommandIntake.offsets` when each arrived after
its step's tick (the model adds its delay to that; :mod:`rsra_sim.link`), counted in the
loop's own ticks (:attr:`~CommandIntake.tick_t`: the ticks since its step's, plus under a
period since the last), not on the wall-clock schedule: after a stall of the loop, or in its
catch-up burst, a command taken in before a tick is in time for that tick.

The callbacks run on the loop's thread (inside ``spin_once``); no locking.
"""
from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["CommandIntake"]


class CommandIntake:
    """Command state shared by the subscriptions' callbacks and the clock loop.

    ``TICKS``: how many recent ticks' times are kept (a command answering an older step is
    timed against the wall-clock schedule instead).

    Parameters
    ----------
    lockstep : bool
        Clock mode (see module docstring).
    lockstep_sources : list of str
        Sources waited for each step (lockstep only).
    period_ns : int
        Step period [ns]; a stamp past ``k * period_ns`` is from the future.
    log : rclpy logger
    """

    TICKS = 4096

    def __init__(self, lockstep: bool, lockstep_sources, period_ns: int, log):
        self.lockstep = lockstep
        self.period_ns = period_ns
        self.log = log
        self.k = 0
        self.rejected = 0
        self.cmds: dict = {}     # source -> (4,) command buffer (see module docstring)
        self.got: dict = {}      # lockstep: source -> answered the step being waited for
        self.waiting = set(lockstep_sources) if lockstep else set()
        self.gone: set = set()   # lockstep sources whose publisher vanished
        self.need = 0            # lockstep: waited-for sources that have not answered yet
        self.subs: dict = {}     # source -> subscription
        self.steps: dict = {}    # source -> step its latest command answers
        self.offsets: dict = {}  # real time with a link model: source -> arrival after tick [s]
        self.t0: float | None = None   # real time with a link model: tick 0 (perf_counter) [s]
        self.period_s = period_ns * 1e-9
        # real time with a link model: when the tick publishing step k ran (perf_counter [s]),
        # at k % TICKS (the loop writes it)
        self.tick_t = [0.0] * self.TICKS
        self._buf = {s: np.zeros(4) for s in ("sas", "vibration_controller")}
        #: source -> distinct steps received (a repeat of the last step is not counted, as
        #: the recorder does not record it): what the bag must hold at least
        self.received_steps = {s: 0 for s in self._buf}
        self._last_step = {s: -1 for s in self._buf}
        self._last_reject_log = -1e9

    def subscribe(self, node, qos) -> None:
        """Create one subscription per command topic (:data:`rsra_common.interfaces.SOURCES`).

        Parameters
        ----------
        node : rclpy.node.Node
        qos : rclpy.qos.QoSProfile
            Profile of every command subscription.
        """
        from rsra_common.interfaces import SOURCES
        from rsra_msgs.msg import SwashplateCommand
        for topic, source in SOURCES.items():
            self.subs[source] = node.create_subscription(
                SwashplateCommand, topic, self._make_callback(source), qos)

    def _make_callback(self, source: str):
        state = self
        isfinite = math.isfinite
        u = self._buf[source]
        ticks = self.TICKS
        last_step = self._last_step
        received_steps = self.received_steps

        def on_command(msg):
            if msg.source != source:
                state.rejected += 1
                state._note_rejection(f"command on the {source} topic with source "
                                      f"{msg.source!r}")
                return
            k = state.k
            step = msg.step
            if step != last_step[source]:
                last_step[source] = step
                received_steps[source] += 1
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if step > k or stamp > k * state.period_ns:
                state.rejected += 1
                state._note_rejection(f"{source} command from the future (step {step}, stamp "
                                      f"{stamp} ns; current step {k})")
                return
            if state.lockstep:
                if step != k:
                    return          # an older step: ignored
                if state.got.get(source, False):
                    return          # a repeat of this step's command
                state.got[source] = True
                if source in state.waiting:
                    state.need -= 1
            u[0] = b = msg.b1s
            u[1] = c = msg.theta_c
            u[2] = a = msg.a1s
            u[3] = t = msg.theta_tr
            if not (isfinite(b) and isfinite(c) and isfinite(a) and isfinite(t)):
                state.rejected += 1
                state._note_rejection(f"non-finite {source} command at step {step}")
                # handed to the actuation anyway: it refuses it and decays the source
            state.cmds[source] = u     # lockstep: this step's; real time: latest since the tick
            state.steps[source] = step
            if state.t0 is not None:   # when it arrived after its step's tick (link model)
                now = time.perf_counter()
                if k - step < ticks:
                    # the ticks since its step's, plus the time since the last one: at most a
                    # period, as a command taken in now counts for the next tick whenever
                    # that comes (after a stall of this loop the wall clock overstates it)
                    per = state.period_s
                    since = min(max(0.0, now - state.tick_t[k % ticks]), per * (1.0 - 1e-6))
                    state.offsets[source] = (k - step) * per + since
                else:
                    state.offsets[source] = now - state.t0 - step * state.period_s
        return on_command

    def _note_rejection(self, what: str) -> None:
        now = time.monotonic()
        if now - self._last_reject_log > 1.0:
            self._last_reject_log = now
            self.log.warning(f"rejected {what} ({self.rejected} rejected so far)")

    # -- lockstep bookkeeping --------------------------------------------------------------
    def missing(self) -> list:
        """Waited-for sources that have not answered the current step.

        Returns
        -------
        list of str
        """
        return [s for s in self.waiting if not self.got.get(s)]

    def drop_vanished(self, k: int) -> bool:
        """Stop waiting for a lockstep source whose publisher has gone (the node died).

        Its last command then goes stale and decays (the actuation's stale path); the source
        is waited for again as soon as a publisher reappears (see :meth:`readd`). Each drop is
        logged.

        Parameters
        ----------
        k : int
            The step being waited for (named in the log).

        Returns
        -------
        bool
            True when a source was dropped and nothing is left to wait for in this step.
        """
        dropped = False
        for source in list(self.waiting):
            if not self.got.get(source) and self.subs[source].get_publisher_count() < 1:
                self.waiting.discard(source)
                self.gone.add(source)
                self.need -= 1
                dropped = True
                self.log.warning(f"lockstep source {source!r} has no publisher any more at step "
                                 f"{k}: continuing without it (its command goes stale)")
        return dropped and self.need <= 0

    def readd(self, k: int) -> None:
        """Wait again for the dropped sources whose publisher is back (logged).

        Parameters
        ----------
        k : int
            The current step (named in the log).
        """
        for source in list(self.gone):
            if self.subs[source].get_publisher_count() > 0:
                self.gone.discard(source)
                self.waiting.add(source)
                self.log.info(f"lockstep source {source!r} is back at step {k}")
