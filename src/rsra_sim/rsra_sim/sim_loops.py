"""The simulator's two clock loops; each one is the whole per-step life of a run.

:class:`LockstepLoop` (``clock_mode: lockstep``): after step k's sensors, wait until every
lockstep source has answered step k (wall-clock timeout ``lockstep_timeout_s``, counted in
``timeouts``), mix, advance. Step 0 is republished every 0.5 s until every source answers it
(discovery is not symmetric: a peer may not yet have matched our publisher). Deterministic,
as fast as the graph allows.

:class:`RealtimeLoop` (``clock_mode: realtime``): paced to the wall clock; at tick k+1 the
latest valid commands received since tick k are mixed into step k. The lateness of every
tick goes into a bounded streaming histogram (:mod:`rsra_sim.latency`); a tick more than
one period late is a deadline miss. The cyclic GC is off in the loop and its young
generation is collected about once a second in a tick's slack. After a stall the loop is
behind the wall clock and catches up, running its late ticks back to back; before each tick
more than a period late it takes in the commands that tick applies, waiting up to
``catch_up_wait_s`` for the answers the schedule needs from the sources still answering
(to step ``k - 1 - pipeline_steps``), so the plant does not run on through the burst with
no controller (a 30-ms stall cost 11-14 dB of 5/rev in its 5-s window that way;
docs/notes/stalls.md). A tick later than ``rebase_lag_s`` is not caught up: the schedule
restarts from it (the missed ticks are skipped, not replayed faster), and each such rebase
is counted; the largest lag, the catch-up waits and the rebases go out in every status
(:meth:`RealtimeLoop.timing`), so the analysis can judge whether the run kept real time.

Both share :class:`ClockLoop`: applying a step (and the periodic status), the counters and
the run summary. The hot paths keep everything in locals and reused buffers: no per-step
allocation beyond what the publications need.
"""
from __future__ import annotations

import gc
import os
import time

from .latency import WindowedLatency
from .stall_trace import StallTrace
from .simulation import Diverged as CoreDiverged

__all__ = ["StartupTimeout", "Diverged", "ClockLoop", "LockstepLoop", "RealtimeLoop"]


class StartupTimeout(RuntimeError):
    """The peers did not appear (or answer step 0) within ``startup_timeout_s``."""


class Diverged(Exception):
    """The core's divergence guard fired while applying a step; ``exc`` is the core's exception."""

    def __init__(self, exc):
        self.exc = exc


class ClockLoop:
    """What both clock modes share (see module docstring).

    Parameters
    ----------
    core : rsra_sim.simulation.SimulatorCore
    out : rsra_sim.sim_outputs.SimOutputs
    intake : rsra_sim.sim_intake.CommandIntake
    spinner : rsra_common.fastspin.SubscriptionSpinner
        The lean wait over the command subscriptions (the hot path).
    executor : rclpy executor
        Spun once with each status message (parameter services, graph events).
    stop : rsra_common.node_common.StopFlag
    n_steps : int or None
        Steps to run (None: until stopped).
    status_period_steps : int
        A SimulatorStatus every this many steps.
    rate_hz : float
        Step rate [Hz] (status, summary).
    time_source : rclpy TimeSource or None
        The node's own sim-time source, fed the published /clock with each status.
    log : rclpy logger
    """

    clock_mode = ""

    def __init__(self, core, out, intake, spinner, executor, stop, *, n_steps,
                 status_period_steps: int, rate_hz: float, time_source, log):
        self.core = core
        self.out = out
        self.intake = intake
        self.spinner = spinner
        self.executor = executor
        self.stop = stop
        self.n_steps = n_steps
        self.status_period_steps = status_period_steps
        self.rate_hz = rate_hz
        self.time_source = time_source
        self.log = log
        self.timeouts = 0
        self.deadline_misses = 0
        self.wall0 = time.monotonic()     # reset when the loop starts

    def apply(self, k: int, cmds: dict, sent: dict | None = None,
              offsets_s: dict | None = None) -> None:
        """Mix ``cmds`` into step k and advance; the applied command goes out with step k+1.

        Every ``status_period_steps`` steps it also publishes a status, feeds the node's time
        source and spins the executor once.

        Parameters
        ----------
        k : int
            The step applied.
        cmds : dict
            source -> command (4,) [rad].
        sent, offsets_s : dict, optional
            source -> step each command answers, and its arrival after its tick [s] (real
            time; see :meth:`rsra_sim.simulation.SimulatorCore.apply`).

        Raises
        ------
        Diverged
            If the core's divergence guard fired.
        """
        try:
            u = self.core.apply(k, cmds, sent, offsets_s)
        except CoreDiverged as exc:
            raise Diverged(exc) from None
        self.out.pending_applied = (k, u)
        if (k + 1) % self.status_period_steps == 0:
            self.publish_status()
            if self.time_source is not None:   # the node's own sim time (log/clock users)
                self.time_source.clock_callback(self.out.msg_clock)
            self.executor.spin_once(timeout_sec=0)   # parameter services, graph events

    def publish_status(self, diverged: bool = False, message: str = "",
                       final: bool = False) -> None:
        """Publish a SimulatorStatus with the loop's counters and timing.

        ``diverged``: the guard fired; ``message``: free text; ``final``: the run's last status
        (its p99 over the whole run, not the recent window).
        """
        from rsra_common.interfaces import SOURCES
        received = {t: self.intake.received_steps[s] for t, s in SOURCES.items()}
        self.out.publish_status(self.core.k, self.clock_mode, self.rate_hz, self.timeouts,
                                self.deadline_misses, self.intake.rejected, self.stale_total(),
                                self.p99_us(recent=not final), diverged, message,
                                self.core.command_path.age.counts, final=final,
                                received=received, timing=self.timing())

    def timing(self) -> dict:
        """The status's timing fields: a dict of ``wall_s`` [s] since the loop started, the
        stale-command policy ``missed_command`` and the ``advanced_commands`` it advanced (the
        real-time loop adds its catch-up figures).
        """
        pred = self.core.actuation.predictor
        return {"wall_s": time.monotonic() - self.wall0,
                "missed_command": self.core.actuation.spec.missed_command,
                "advanced_commands": 0 if pred is None else pred.predicted}

    def stale_total(self) -> int:
        """Stale events summed over the command sources (int)."""
        return sum(s.stale_events for s in self.core.actuation.sources.values())

    def p99_us(self, recent: bool = True) -> float:
        """Tick lateness p99 [us], recent window (``recent``) or whole run; 0 in lockstep."""
        return 0.0

    def summary(self, wall: float) -> str:
        """One line: steps, simulated and wall time (``wall`` [s]), real-time factor, counters."""
        k = self.core.k
        sim_t = k * self.out.period_ns * 1e-9
        return (f"{k} steps ({sim_t:.3f} s simulated in {wall:.3f} s wall, real-time factor "
                f"{(sim_t / wall if wall > 0 else float('inf')):.2f}), "
                f"lockstep_timeouts={self.timeouts}, rejected_commands={self.intake.rejected}, "
                f"stale_commands={self.stale_total()}, {self.age_summary()}")

    def age_summary(self) -> str:
        """The command-age counts (and the link model's, the predictor's) for the final line."""
        path = self.core.command_path
        a0, a1, a2 = path.age.counts
        n = max(a0 + a1 + a2, 1)
        s = (f"command_age late 0/1/2+ steps={a0}/{a1}/{a2} "
             f"({100.0 * (a1 + a2) / n:.3f} % late)")
        if path.link is not None:
            s += f", link lost {path.link.lost} of {path.link.sent} commands"
        pred = self.core.actuation.predictor
        if pred is not None:
            s += f", {pred.predicted} missed commands advanced along N/rev"
        return s


class LockstepLoop(ClockLoop):
    """Step k waits for every lockstep source's command for step k (see module docstring).

    Arguments as :class:`ClockLoop`, plus ``lockstep_timeout_s`` (longest wait for a step's
    commands [s], wall clock) and ``startup_timeout_s`` (named in :class:`StartupTimeout`).
    """

    clock_mode = "lockstep"

    def __init__(self, *args, lockstep_timeout_s: float, startup_timeout_s: float, **kw):
        super().__init__(*args, **kw)
        self.lockstep_timeout_s = lockstep_timeout_s
        self.startup_timeout_s = startup_timeout_s
        self._last_timeout_log = -1e9

    def run(self, t_end: float) -> None:
        """Run until ``n_steps`` or a stop; ``t_end`` [s, monotonic] bounds the wait for step 0.

        Raises
        ------
        StartupTimeout
            If a lockstep source has not answered step 0 by ``t_end``.
        Diverged
            If the core's divergence guard fired.
        """
        self.wall0 = time.monotonic()
        ex = self.spinner
        core = self.core
        intake = self.intake
        publish_sensors = self.out.publish_sensors
        timeout = self.lockstep_timeout_s
        waiting = intake.waiting
        stop = self.stop
        n_steps = self.n_steps
        k = 0
        first = True
        while (n_steps is None or k < n_steps) and not stop.set:
            intake.k = k
            intake.got.clear()
            intake.cmds.clear()
            if intake.gone and k % self.status_period_steps == 0:
                intake.readd(k)
            intake.need = n_wait = len(waiting)
            fr = core.sensors(k, copy=False)
            publish_sensors(k, fr)
            if first:
                first = False
                if n_wait:
                    self._answer_step0(k, fr, t_end)
                self.log.info("running")
            else:
                t_dead = time.monotonic() + timeout
                while intake.need > 0:
                    ex.spin_once(min(0.1, max(0.0, t_dead - time.monotonic())))
                    if intake.need <= 0:
                        break
                    if intake.drop_vanished(k):
                        break
                    now = time.monotonic()
                    if now >= t_dead:
                        self._timed_out(k, now)
                        break
                    if stop.set:
                        break
            if stop.set:
                break
            self.apply(k, intake.cmds)
            k += 1
        intake.k = k

    def _answer_step0(self, k: int, fr, t_end: float) -> None:
        """Step 0: republish every 0.5 s until every lockstep source answers (asymmetric
        discovery)."""
        intake = self.intake
        stop = self.stop
        t_re = time.monotonic() + 0.5
        while intake.need > 0 and not stop.set:
            self.spinner.spin_once(0.05)
            now = time.monotonic()
            if now > t_end:
                raise StartupTimeout(f"startup timed out after {self.startup_timeout_s:g} s: "
                                     f"no answer to step 0 from {intake.missing()}")
            if intake.need > 0 and now > t_re:
                t_re = now + 0.5
                self.out.publish_sensors(k, fr)

    def _timed_out(self, k: int, now: float) -> None:
        self.timeouts += 1
        if now - self._last_timeout_log > 2.0:
            self._last_timeout_log = now
            self.log.warning(f"lockstep timeout at step {k}: no command from "
                             f"{self.intake.missing()} within {self.lockstep_timeout_s:g} s "
                             f"({self.timeouts} timeouts so far)")


class RealtimeLoop(ClockLoop):
    """Paced to the wall clock, the latest commands mixed at each tick (see module docstring).

    Parameters
    ----------
    *args, **kw
        As :class:`ClockLoop`.
    rt_priority : int
        SCHED_FIFO priority to ask for (0: none; a refusal is logged).
    rt_margin_s : float
        The last ``rt_margin_s`` [s] before a tick are polled, not waited.
    catch_up_wait_s : float
        Longest wait of a late tick for the commands it applies [s] (0: none).
    rebase_lag_s : float
        A tick later than this restarts the schedule [s] (0: never).
    """

    clock_mode = "realtime"

    def __init__(self, *args, rt_priority: int, rt_margin_s: float,
                 catch_up_wait_s: float = 0.002, rebase_lag_s: float = 0.05, **kw):
        super().__init__(*args, **kw)
        self.rt_priority = rt_priority
        self.rt_margin_s = rt_margin_s
        self.catch_up_wait_s = float(catch_up_wait_s)
        #: a tick later than this is not caught up: the schedule restarts from it (0: never)
        self.rebase_lag_s = float(rebase_lag_s)
        self.rebases = 0
        self.max_lag_s = 0.0
        self.catch_up = {"ticks": 0, "timeouts": 0, "wait_ms": 0.0}
        self.lateness = WindowedLatency(window=5000)
        self.gc_stats = {"passes": 0, "collected": 0, "max_ms": 0.0}
        self.stalls = StallTrace(threshold_s=0.010)

    def run(self) -> None:
        """Run until ``n_steps`` or a stop (GC off and, if asked, SCHED_FIFO while it runs).

        Raises
        ------
        Diverged
            If the core's divergence guard fired.
        """
        self._enter_realtime()
        self.log.info("running")
        self.wall0 = time.monotonic()
        try:
            self._loop(self.out.period_ns * 1e-9, time.perf_counter())
        finally:
            gc.enable()
            self.stalls.close()
        self.intake.k = self.core.k

    def _enter_realtime(self) -> None:
        """Best effort for a periodic loop in Python: no cyclic GC pauses, a FIFO priority."""
        gc.collect()
        gc.freeze()      # everything allocated so far is never scanned again
        gc.disable()     # the loop allocates little and nothing cyclic
        if self.rt_priority > 0:
            try:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.rt_priority))
                self.log.info(f"real time: SCHED_FIFO priority {self.rt_priority}")
            except (AttributeError, OSError) as exc:
                self.log.warning(f"real time: SCHED_FIFO priority {self.rt_priority} not "
                                 f"available ({exc}); running at normal priority")

    def _loop(self, period: float, t0: float) -> None:
        ex = self.spinner
        core = self.core
        intake = self.intake
        publish_sensors = self.out.publish_sensors
        stop = self.stop
        n_steps = self.n_steps
        margin = self.rt_margin_s
        lateness = self.lateness.add
        k = 0
        gc_every = max(1, int(round(1.0 / period)))     # about once a second
        gc_next = gc_every
        gcs = self.gc_stats
        stalls = self.stalls
        timing = self.core.command_path.link is not None   # arrival times for the link model
        if timing:
            intake.t0, intake.period_s = t0, period
        tick_t = intake.tick_t
        n_ticks = intake.TICKS
        catch_up = self.catch_up_wait_s
        behind = 1 + self.core.command_path.pipeline_steps
        rebase_lag = self.rebase_lag_s if self.rebase_lag_s > 0.0 else float("inf")
        max_lag = 0.0
        stalls.start(time.perf_counter())
        while not stop.set:
            deadline = t0 + k * period
            gc_ran = False
            if k >= gc_next and deadline - time.perf_counter() > 0.0015:
                # The cyclic collector is off in the loop (no pauses at random ticks); collect
                # the young generation here, in a tick's slack, so that cycles made by rclpy
                # or the numerics do not accumulate over a long run.
                gc_next = k + gc_every
                tg = time.perf_counter()
                gcs["collected"] += gc.collect(1 if gcs["passes"] % 10 == 9 else 0)
                gcs["passes"] += 1
                gcs["max_ms"] = max(gcs["max_ms"], 1e3 * (time.perf_counter() - tg))
                gc_ran = True
            # wait for the tick, taking in commands meanwhile
            while True:
                rem = deadline - time.perf_counter()
                if rem <= 0:
                    break
                if rem > margin:
                    ex.spin_once(rem - margin)
                else:
                    ex.spin_once(0)
            now = time.perf_counter()
            late = now - deadline
            lateness(late)
            if late > max_lag:
                self.max_lag_s = max_lag = late
            if late > rebase_lag and k > 0:
                # Too far behind to catch up in real time: the schedule restarts from this
                # tick (the missed ticks are skipped, not replayed faster), counted.
                t0 += late
                self.rebases += 1
                if timing:
                    intake.t0 = t0
            if late > period and k > 0 and catch_up > 0.0:   # behind: the previous slot gone
                self._catch_up(k - behind, now + catch_up)
                now = time.perf_counter()
            stalls.tick(now, late, k, gc_ran)
            if late > period:
                self.deadline_misses += 1
            if k > 0:
                cmds = intake.cmds
                intake.cmds = {}
                self.apply(k - 1, cmds, intake.steps, intake.offsets if timing else None)
            if n_steps is not None and k >= n_steps:
                break
            intake.k = k
            t_a = time.perf_counter()
            tick_t[k % n_ticks] = t_a
            fr = core.sensors(k, copy=False)
            t_s = time.perf_counter()
            publish_sensors(k, fr)
            t_p = time.perf_counter()
            stalls.work_done(t_p, (t_a - now, t_s - t_a, t_p - t_s))
            k += 1

    def _catch_up(self, need: int, t_lim: float) -> None:
        """A late tick: take in what has arrived, and wait (until ``t_lim``, perf_counter
        [s]) for the answer to step ``need`` from every source that answered recently."""
        c = self.catch_up
        c["ticks"] += 1
        t = time.perf_counter()
        steps = self.intake.steps
        recent = need - max(self.core.actuation.stale_after.values(), default=0)
        spin = self.spinner.spin_once
        spin(0)
        while True:
            if all(v >= need for v in steps.values() if v >= recent):
                break
            rem = t_lim - time.perf_counter()
            if rem <= 0.0:
                c["timeouts"] += 1
                break
            spin(rem)
        c["wait_ms"] += 1e3 * (time.perf_counter() - t)

    def timing(self) -> dict:
        """:meth:`ClockLoop.timing` plus ``catch_up_ticks``, ``catch_up_timeouts``,
        ``catch_up_wait_s`` [s], ``max_lag_s`` [s], ``rebases`` and ``rebase_lag_s`` [s].
        """
        c = self.catch_up
        return {**super().timing(), "catch_up_ticks": c["ticks"],
                "catch_up_timeouts": c["timeouts"], "catch_up_wait_s": 1e-3 * c["wait_ms"],
                "max_lag_s": self.max_lag_s, "rebases": self.rebases,
                "rebase_lag_s": self.rebase_lag_s}

    def p99_us(self, recent: bool = True) -> float:
        """Tick lateness p99 [us], last 5000..10000 ticks (``recent``) or run; 0 before a tick."""
        lat = self.lateness
        if lat.count == 0:
            return 0.0
        if recent:
            return lat.recent_quantile(0.99) * 1e6
        return lat.all.quantiles([0.99])[0] * 1e6

    def summary(self, wall: float) -> str:
        """The final line with deadline misses, jitter, GC, catch-up and stalls (``wall`` [s])."""
        s = super().summary(wall)
        h = self.lateness.all
        n = h.count
        p50, p99 = (1e6 * v for v in h.quantiles([0.5, 0.99]))
        mx = h.max * 1e6
        s += (f", deadline_misses={self.deadline_misses} "
              f"({100.0 * self.deadline_misses / max(n, 1):.3f} %), jitter p50={p50:.1f} us "
              f"p99={p99:.1f} us max={mx:.1f} us")
        g = self.gc_stats
        if g:
            s += (f", gc {g['passes']} passes in tick slack, {g['collected']} objects "
                  f"collected, longest {g['max_ms']:.2f} ms")
        c = self.catch_up
        s += (f", catch-up {c['ticks']} late ticks waited {c['wait_ms']:.1f} ms in all for "
              f"their commands ({c['timeouts']} timed out), max lag {1e3 * self.max_lag_s:.1f} "
              f"ms, {self.rebases} rebases past {1e3 * self.rebase_lag_s:g} ms")
        s += f"; stalls: {self.stalls.summary()}"
        return s
