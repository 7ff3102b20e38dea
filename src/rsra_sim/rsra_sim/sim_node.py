"""RSRA hover simulator node ``rsra_simulator`` (``ros2 run rsra_sim sim_node``).

The ROS shell around :class:`rsra_sim.simulation.SimulatorCore`. Per step k it publishes, in
this order, ``/clock`` (t_k), FuselageAccel, FuselageState and RotorState (last: the
controller's trigger), all stamped ``k * period_ns`` with ``step = k``; after mixing the
commands it publishes ``/rsra/swashplate/applied`` (source "applied", the u held over step k),
and every ``status_period_steps`` plus once at the end a SimulatorStatus.

Clock modes
-----------
``lockstep`` (default): after step k's sensors, wait until every source in
``lockstep_sources`` has answered step k (wall-clock timeout ``lockstep_timeout_s``, counted
in ``lockstep_timeouts``), mix, advance. Deterministic, as fast as the graph allows.
``realtime``: paced to the wall clock; at tick k+1 the latest valid commands received since
tick k are mixed into step k (a source silent for more than ``stale_after_steps`` steps goes
stale in the actuation). Lateness of every tick is counted in a bounded streaming histogram
(:mod:`rsra_sim.latency`: fixed memory however long the run): deadline misses (a tick more
than one period late), p99 of the last 5000-10000 ticks in the status, p50/p99/max and
missed % at the end.

Commands: ``/rsra/swashplate/sas`` must carry source "sas", ``/rsra/swashplate/vibration``
source "vibration_controller"; a wrong source, a step or stamp from the future, or a
non-finite value is rejected and counted (``rejected_commands``; non-finite ones also make
the actuation decay that source). Commands for older steps are ignored.

Startup (no sleeps): wait, bounded by ``startup_timeout_s``, until each lockstep source's
command topic has a publisher and the sensor topics have their subscribers (``sas`` needs a
FuselageState subscriber, ``vibration_controller`` a RotorState one, plus
``wait_for_subscribers`` entries ``"<topic>:<count>"``); log "ready". In lockstep, step 0 is
republished every 0.5 s until every lockstep source answers it (discovery is not symmetric:
a peer may not yet have matched our publisher); receivers treat a repeated step as a repeat.
Then log "running".

Exit codes: 0 finished (``duration_s``) or SIGINT/SIGTERM; 2 bad parameter/config (named);
3 diverged; 4 peers not found within ``startup_timeout_s``.
"""
from __future__ import annotations

import gc
import math
import os
import sys
import time
from array import array

import numpy as np

from .latency import WindowedLatency
from rsra_common.node_common import (EXIT_DIVERGED, EXIT_PARAM, EXIT_STARTUP, ParamError,
                                     config_path, declare, install_stop_handlers)

from .node_params import load_settings_param

CLOCK_MODES = ("lockstep", "realtime")


class StartupTimeout(RuntimeError):
    pass


class SimNode:
    """Owns an rclpy Node; :meth:`run` is the whole life of the simulator."""

    def __init__(self, stop):
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        self._stop = stop
        self.node = Node("rsra_simulator")
        # use_sim_time defaults to true here (every node of the graph runs on sim time); the
        # simulator is the clock: it sets its own ROS time each step instead of listening to
        # the /clock it publishes (see _create_entities).
        if "use_sim_time" not in getattr(self.node, "_parameter_overrides", {}):
            self.node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        self.log = self.node.get_logger()
        self._read_parameters()
        self._build()

    # -- parameters ---------------------------------------------------------------------
    def _read_parameters(self):
        n = self.node
        from rsra_common.interfaces import SOURCES, SENSOR_TOPICS, CLOCK, CMD_APPLIED, SIM_STATUS, TRUTH
        self.model_file = declare(n, "model_file", "") or config_path("rsra_hover_model.yaml")
        self.simulator_file = declare(n, "simulator_file", "") or config_path("simulator.yaml")
        self.seed = declare(n, "seed", 0, minimum=0, maximum=2 ** 63 - 1)
        self.step_rate_param = declare(n, "step_rate_hz", 0.0, minimum=0.0, maximum=20000.0)
        self.clock_mode = declare(n, "clock_mode", "lockstep", choices=CLOCK_MODES)
        self.duration_s = declare(n, "duration_s", 0.0, minimum=0.0)
        # empty strings are dropped: a params file cannot type an empty list, so [""] = none
        self.lockstep_sources = [s for s in declare(n, "lockstep_sources",
                                                    ["sas", "vibration_controller"]) if s]
        valid = tuple(SOURCES.values())
        for s in self.lockstep_sources:
            if s not in valid:
                raise ParamError("lockstep_sources",
                                 f"unknown source {s!r} (known: {', '.join(valid)})")
        if len(set(self.lockstep_sources)) != len(self.lockstep_sources):
            raise ParamError("lockstep_sources", "duplicate entries")
        self.lockstep_timeout_s = declare(n, "lockstep_timeout_s", 2.0, minimum=0.0,
                                          exclusive_minimum=True, maximum=3600.0)
        self.startup_timeout_s = declare(n, "startup_timeout_s", 60.0, minimum=0.0,
                                         exclusive_minimum=True)
        self.status_period_steps = declare(n, "status_period_steps", 50, minimum=1)
        wfs = declare(n, "wait_for_subscribers", [])
        published = set(SENSOR_TOPICS) | {CLOCK, CMD_APPLIED, SIM_STATUS, TRUTH}
        self.wait_for = {}
        for entry in wfs:
            topic, sep, count = entry.rpartition(":")
            try:
                c = int(count)
            except ValueError:
                c = -1
            if not sep or topic not in published or c < 0:
                raise ParamError("wait_for_subscribers",
                                 f"entry {entry!r}: expected '<topic>:<count>' with topic one of "
                                 f"{', '.join(sorted(published))} and count >= 0")
            self.wait_for[topic] = max(self.wait_for.get(topic, 0), c)
        self.overrides_yaml = declare(n, "overrides_yaml", "")
        self.fault_drop_accel_after_s = declare(n, "fault_drop_accel_after_s", -1.0)
        self.fault_nan_accel_at_s = declare(n, "fault_nan_accel_at_s", -1.0)
        self.rt_priority = declare(n, "realtime_priority", 10, minimum=0, maximum=99)
        self.rt_margin_s = declare(n, "realtime_spin_margin_s", 0.0005, minimum=0.0,
                                   maximum=0.1)

    def _build(self):
        from rsra_common.config import ConfigError
        from rsra_common.interfaces import period_ns
        from rsra_common.model import load_model
        from .simulation import SimulatorCore
        try:
            model, _ = load_model(self.model_file)
        except ConfigError as exc:
            raise ParamError("model_file", str(exc)) from None
        settings = load_settings_param(self.simulator_file, self.overrides_yaml,
                                       self.step_rate_param)
        try:
            self.period_ns = period_ns(settings.step_rate_hz)
        except ValueError as exc:
            raise ParamError("step_rate_hz", str(exc)) from None
        self.settings = settings
        self.rate = settings.step_rate_hz
        from .blade_element.params import TrimError  # no numba import
        try:
            self.core = SimulatorCore(model, settings, seed=self.seed)
        except (TrimError, ConfigError) as exc:        # the blade-element plant's trim/params
            raise ParamError("simulator_file", str(exc)) from None
        tr = getattr(self.core.plant, "trim_result", None)
        if tr is not None:                      # blade-element plant: its trim, in the log
            self.log.info(tr.table())
        self.n_steps = (int(round(self.duration_s * self.rate)) if self.duration_s > 0 else None)
        self.drop_accel_k = (math.ceil(self.fault_drop_accel_after_s * self.rate - 1e-9)
                             if self.fault_drop_accel_after_s >= 0 else None)
        self.nan_accel_k = (math.ceil(self.fault_nan_accel_at_s * self.rate - 1e-9)
                            if self.fault_nan_accel_at_s >= 0 else None)

    # -- ROS entities -------------------------------------------------------------------
    def _create_entities(self):
        from rclpy.executors import SingleThreadedExecutor
        from rosgraph_msgs.msg import Clock
        from rsra_msgs.msg import (FuselageAccel, FuselageState, RotorState, SimulatorStatus,
                                   SwashplateCommand, TruthAccel)
        from rsra_common import interfaces as I
        n = self.node
        q = I.qos("data")
        qs = I.qos("stream")
        self.pub_clock = n.create_publisher(Clock, I.CLOCK, I.qos("clock"))
        self.pub_accel = n.create_publisher(FuselageAccel, I.ACCEL, qs)
        self.pub_fus = n.create_publisher(FuselageState, I.FUSELAGE_STATE, qs)
        self.pub_rotor = n.create_publisher(RotorState, I.ROTOR_STATE, qs)
        self.pub_applied = n.create_publisher(SwashplateCommand, I.CMD_APPLIED, qs)
        self.pub_status = n.create_publisher(SimulatorStatus, I.SIM_STATUS, qs)
        # judging only: no controller subscribes to it (the recorder and analysis do)
        self.pub_truth = n.create_publisher(TruthAccel, I.TRUTH, qs)
        self.msg_truth = TruthAccel()
        I.fill_header(self.msg_truth, 0, self.core.frame_id)
        self.msg_truth.points = int(self.core.plant.truth_points)
        self.msg_truth.sample_period_s = self.core.dt / self.core.plant.truth_points
        self.msg_clock = Clock()
        self.msg_accel = FuselageAccel()
        self.msg_fus = FuselageState()
        self.msg_rotor = RotorState()
        self.msg_applied = SwashplateCommand()
        self.msg_status = SimulatorStatus()
        I.fill_header(self.msg_accel, 0, self.core.frame_id)
        I.fill_header(self.msg_fus, 0, "body")
        I.fill_header(self.msg_rotor, 0, "rotor")
        I.fill_header(self.msg_applied, 0, "swashplate")
        self.msg_applied.source = "applied"
        self.msg_rotor.omega = float(self.core.omega)
        self.msg_rotor.n_blades = int(self.core.n_blades)
        self.subs = {}
        for topic, source in I.SOURCES.items():
            self.subs[source] = n.create_subscription(
                SwashplateCommand, topic, self._make_callback(source), q)
        self.topic_pub = {I.CLOCK: self.pub_clock, I.ACCEL: self.pub_accel,
                          I.FUSELAGE_STATE: self.pub_fus, I.ROTOR_STATE: self.pub_rotor,
                          I.CMD_APPLIED: self.pub_applied, I.SIM_STATUS: self.pub_status,
                          I.TRUTH: self.pub_truth}
        need = dict(self.wait_for)
        if "sas" in self.lockstep_sources:
            need[I.FUSELAGE_STATE] = max(need.get(I.FUSELAGE_STATE, 0), 1)
        if "vibration_controller" in self.lockstep_sources:
            need[I.ROTOR_STATE] = max(need.get(I.ROTOR_STATE, 0), 1)
        self.need_subscribers = need
        self.executor = SingleThreadedExecutor(context=n.context)
        self.executor.add_node(n)
        # hot path: wait on the two command subscriptions only (parameter services etc. are
        # served by executor.spin_once(0) with each status message)
        from rsra_common.fastspin import SubscriptionSpinner
        self.spinner = SubscriptionSpinner(n, list(self.subs.values()), self.executor)
        # sim time without subscribing to our own /clock
        ts = getattr(n, "_time_source", None)
        if ts is not None and getattr(ts, "_clock_sub", None) is not None:
            n.destroy_subscription(ts._clock_sub)
            ts._clock_sub = None
        self._time_source = ts if (ts is not None and ts.ros_time_is_active) else None

    # -- command intake -------------------------------------------------------------------
    def _make_callback(self, source):
        state = self
        isfinite = math.isfinite

        def on_command(msg):
            # Called from the executor; ``state.k`` is the step being waited for (lockstep)
            # or the last published step (real time).
            if msg.source != source:
                state.rejected += 1
                state._note_rejection(f"command on the {source} topic with source "
                                      f"{msg.source!r}")
                return
            k = state.k
            step = msg.step
            stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if step > k or stamp > k * state.period_ns:
                state.rejected += 1
                state._note_rejection(f"{source} command from the future (step {step}, stamp "
                                      f"{stamp} ns; current step {k})")
                return
            if state.lockstep:
                if step != k:
                    return          # an older step: ignored
                if state._got.get(source, False):
                    return          # a repeat of this step's command
                state._got[source] = True
                if source in state._waiting:
                    state._need -= 1
            u = state._cmd_buf[source]
            u[0] = b = msg.b1s
            u[1] = c = msg.theta_c
            u[2] = a = msg.a1s
            u[3] = t = msg.theta_tr
            if not (isfinite(b) and isfinite(c) and isfinite(a) and isfinite(t)):
                state.rejected += 1
                state._note_rejection(f"non-finite {source} command at step {step}")
                # handed to the actuation anyway: it refuses it and decays the source
            state._cmds[source] = u     # lockstep: this step's; real time: latest since the tick
        return on_command

    def _note_rejection(self, what):
        now = time.monotonic()
        if now - self._last_reject_log > 1.0:
            self._last_reject_log = now
            self.log.warning(f"rejected {what} ({self.rejected} rejected so far)")

    # -- publishing -------------------------------------------------------------------------
    def _publish_sensors(self, k, fr):
        stamp = k * self.period_ns
        sec, nsec = divmod(stamp, 1_000_000_000)
        c = self.msg_clock
        c.clock.sec = sec
        c.clock.nanosec = nsec
        self.pub_clock.publish(c)
        if self.drop_accel_k is None or k < self.drop_accel_k:
            m = self.msg_accel
            h = m.header.stamp
            h.sec = sec
            h.nanosec = nsec
            m.step = k
            a = fr.accel.tolist()
            if k == self.nan_accel_k:
                a = [math.nan] * 6
            m.u_dot, m.v_dot, m.w_dot, m.p_dot, m.q_dot, m.r_dot = a
            self.pub_accel.publish(m)
        m = self.msg_fus
        h = m.header.stamp
        h.sec = sec
        h.nanosec = nsec
        m.step = k
        (m.u, m.v, m.w, m.p, m.q, m.r, m.phi, m.theta, m.psi) = fr.fuselage.tolist()
        self.pub_fus.publish(m)
        m = self.msg_rotor
        h = m.header.stamp
        h.sec = sec
        h.nanosec = nsec
        m.step = k
        m.azimuth = float(fr.azimuth)
        m.omega = float(fr.omega)   # follows a rotor-speed ramp
        # array('d', bytes) is the setter's fast path for float64[] fields
        m.blade_flap = array("d", fr.blade_flap.tobytes())
        m.blade_flap_rate = array("d", fr.blade_flap_rate.tobytes())
        m.mbc = array("d", fr.mbc.tobytes())
        m.mbc_rate = array("d", fr.mbc_rate.tobytes())
        self.pub_rotor.publish(m)
        self._flush_applied()

    def _flush_applied(self):
        # The applied command of step k-1 goes out right after step k's sensors: off the
        # critical path (the peers compute while we publish it); order on its topic unchanged.
        p = self._pending_applied
        if p is not None:
            self._pending_applied = None
            self._publish_applied(*p)
            self._publish_truth(p[0])

    def _publish_truth(self, k):
        # the core's truth buffers hold step k until the next apply()
        core = self.core
        m = self.msg_truth
        h = m.header.stamp
        h.sec, h.nanosec = divmod(k * self.period_ns, 1_000_000_000)
        m.step = k
        ts = core.truth_samples
        m.u_dot = array("d", ts[:, 0].tobytes())
        m.v_dot = array("d", ts[:, 1].tobytes())
        m.w_dot = array("d", ts[:, 2].tobytes())
        m.p_dot = array("d", ts[:, 3].tobytes())
        m.q_dot = array("d", ts[:, 4].tobytes())
        m.r_dot = array("d", ts[:, 5].tobytes())
        m.mean = core.truth_mean
        m.velocity = core.truth_velocity
        self.pub_truth.publish(m)

    def _publish_applied(self, k, u):
        m = self.msg_applied
        h = m.header.stamp
        h.sec, h.nanosec = divmod(k * self.period_ns, 1_000_000_000)
        m.step = k
        m.b1s, m.theta_c, m.a1s, m.theta_tr = u.tolist()
        act = self.core.actuation
        m.saturated = bool(act.saturated.any())
        m.rate_limited = bool(act.rate_limited.any())
        m.stale_hold = any(s.decaying for s in act.sources.values())
        self.pub_applied.publish(m)

    def _stale_total(self):
        return sum(s.stale_events for s in self.core.actuation.sources.values())

    def _p99_us(self, recent=True):
        lat = self.lateness
        if lat.count == 0:
            return 0.0
        if recent:
            return lat.recent_quantile(0.99) * 1e6
        return lat.all.quantiles([0.99])[0] * 1e6

    def _publish_status(self, diverged=False, message="", final=False):
        m = self.msg_status
        k = self.core.k
        h = m.header.stamp
        h.sec, h.nanosec = divmod(k * self.period_ns, 1_000_000_000)
        m.step = k
        m.clock_mode = self.clock_mode
        m.step_rate_hz = float(self.rate)
        m.lockstep_timeouts = self.timeouts
        m.deadline_misses = self.deadline_misses
        m.rejected_commands = self.rejected
        m.stale_commands = self._stale_total()
        m.latency_p99_us = self._p99_us(recent=not final) if not self.lockstep else 0.0
        m.diverged = diverged
        m.message = message
        self.pub_status.publish(m)

    # -- startup --------------------------------------------------------------------------
    def _missing(self):
        from rsra_common.interfaces import SOURCES
        topic_of = {v: k for k, v in SOURCES.items()}
        miss = []
        for s in self.lockstep_sources:
            if self.subs[s].get_publisher_count() < 1:
                miss.append(f"a publisher of {topic_of[s]} (source {s!r})")
        for topic, count in sorted(self.need_subscribers.items()):
            have = self.topic_pub[topic].get_subscription_count()
            if have < count:
                miss.append(f"{count} subscriber(s) of {topic} (have {have})")
        return miss

    def _wait_ready(self, t_end):
        ex = self.executor
        while True:
            miss = self._missing()
            if not miss:
                return
            if self._stop.set:
                raise KeyboardInterrupt
            if time.monotonic() > t_end:
                raise StartupTimeout("startup timed out after %g s waiting for %s"
                                     % (self.startup_timeout_s, "; ".join(miss)))
            ex.spin_once(timeout_sec=0.05)

    # -- main loops -----------------------------------------------------------------------
    def run(self) -> int:
        self._create_entities()
        self.k = 0
        self.lockstep = self.clock_mode == "lockstep"
        self.rejected = 0
        self.timeouts = 0
        self.deadline_misses = 0
        self.lateness = WindowedLatency(window=5000)
        self._last_reject_log = -1e9
        self._last_timeout_log = -1e9
        self._pending_applied = None
        self._cmd_buf = {s: np.zeros(4) for s in ("sas", "vibration_controller")}
        self._cmds = {}
        self._got = {}
        self._waiting = set(self.lockstep_sources) if self.lockstep else set()
        self._gone = set()   # lockstep sources whose publisher vanished
        self._need = 0
        t_end = time.monotonic() + self.startup_timeout_s
        self.log.info(f"waiting for peers ({self.clock_mode}, {self.rate:g} Hz, lockstep "
                      f"sources {self.lockstep_sources}, subscribers {self.need_subscribers})")
        try:
            self._wait_ready(t_end)
            self.log.info("ready")
            wall0 = time.monotonic()
            if self.lockstep:
                self._run_lockstep(t_end)
            else:
                self._run_realtime()
        except StartupTimeout as exc:
            self.log.error(str(exc))
            return EXIT_STARTUP
        except KeyboardInterrupt:
            self.log.info("interrupted before start")
            return 0
        except _Diverged as d:
            exc = d.exc
            msg = str(exc)
            self.log.error(f"DIVERGED: {msg}")
            self._flush_applied()
            self._publish_status(diverged=True, message=msg, final=True)
            self._flush()
            self.log.info("finished (diverged): " + self._summary(time.monotonic() - wall0))
            return EXIT_DIVERGED
        wall = time.monotonic() - wall0
        self._flush_applied()
        summary = self._summary(wall)
        self._publish_status(message=("interrupted: " if self._stop.set else "finished: ")
                             + summary, final=True)
        # Logged at the end of the loop (its wall stamp times the run), then the bounded
        # wait for the readers' acknowledgements.
        self.log.info(("interrupted: " if self._stop.set else "finished: ") + summary)
        self._flush()
        return 0

    def _summary(self, wall):
        k = self.core.k
        sim_t = k * self.period_ns * 1e-9
        s = (f"{k} steps ({sim_t:.3f} s simulated in {wall:.3f} s wall, real-time factor "
             f"{(sim_t / wall if wall > 0 else float('inf')):.2f}), "
             f"lockstep_timeouts={self.timeouts}, rejected_commands={self.rejected}, "
             f"stale_commands={self._stale_total()}")
        if not self.lockstep:
            h = self.lateness.all
            n = h.count
            p50, p99 = (1e6 * v for v in h.quantiles([0.5, 0.99]))
            mx = h.max * 1e6
            s += (f", deadline_misses={self.deadline_misses} "
                  f"({100.0 * self.deadline_misses / max(n, 1):.3f} %), jitter p50={p50:.1f} us "
                  f"p99={p99:.1f} us max={mx:.1f} us")
            g = getattr(self, "gc_stats", None)
            if g:
                s += (f", gc {g['passes']} passes in tick slack, {g['collected']} objects "
                      f"collected, longest {g['max_ms']:.2f} ms")
        return s

    def _flush(self, bound_s: float = 4.0):
        """Wait (bounded) until every reliable reader acknowledged everything published.

        A reader that fell behind (a recorder on a loaded machine) may still need
        repairs from the writers' histories; leaving before they are acknowledged would
        lose the end of the run. Acknowledgements come with the writers' heartbeat
        cycle, so this typically takes a fraction of a second; it never exceeds
        ``bound_s`` in total.
        """
        from rclpy.duration import Duration
        t0 = time.monotonic()
        deadline = t0 + bound_s
        for pub in (self.pub_accel, self.pub_fus, self.pub_rotor, self.pub_applied,
                    self.pub_truth, self.pub_clock, self.pub_status):
            left = deadline - time.monotonic()
            if left <= 0:
                self.log.warning(f"not every reader acknowledged within {bound_s:g} s")
                break
            try:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception as exc:  # noqa: BLE001 - best effort at exit; say why it failed
                self.log.warning(f"cannot wait for acknowledgements on {pub.topic_name}: {exc}")
            dt = time.monotonic() - t0
            if dt > 0.5 and pub is self.pub_status:
                self.log.info(f"waited {dt:.2f} s for the readers' acknowledgements")

    def _step_apply(self, k, cmds):
        from .simulation import Diverged
        try:
            u = self.core.apply(k, cmds)
        except Diverged as exc:
            raise _Diverged(exc) from None
        self._pending_applied = (k, u)
        if (k + 1) % self.status_period_steps == 0:
            self._publish_status()
            if self._time_source is not None:   # the node's own sim time (log/clock users)
                self._time_source.clock_callback(self.msg_clock)
            self.executor.spin_once(timeout_sec=0)   # parameter services, graph events

    def _run_lockstep(self, t_end):
        ex = self.spinner
        core = self.core
        timeout = self.lockstep_timeout_s
        waiting = self._waiting
        stop = self._stop
        n_steps = self.n_steps
        k = 0
        first = True
        while (n_steps is None or k < n_steps) and not stop.set:
            self.k = k
            self._got.clear()
            self._cmds.clear()
            if self._gone and k % self.status_period_steps == 0:
                self._readd_sources(k)
            self._need = n_wait = len(waiting)
            fr = core.sensors(k, copy=False)
            self._publish_sensors(k, fr)
            if first:
                # step 0: republish until every lockstep source answers (asymmetric discovery)
                first = False
                if n_wait:
                    t_re = time.monotonic() + 0.5
                    while self._need > 0 and not stop.set:
                        ex.spin_once(0.05)
                        now = time.monotonic()
                        if now > t_end:
                            missing = [s for s in waiting if not self._got.get(s)]
                            raise StartupTimeout(f"startup timed out after "
                                                 f"{self.startup_timeout_s:g} s: no answer to "
                                                 f"step 0 from {missing}")
                        if self._need > 0 and now > t_re:
                            t_re = now + 0.5
                            self._publish_sensors(k, fr)
                self.log.info("running")
            else:
                t_dead = time.monotonic() + timeout
                while self._need > 0:
                    ex.spin_once(min(0.1, max(0.0, t_dead - time.monotonic())))
                    if self._need <= 0:
                        break
                    if self._drop_vanished_sources(k):
                        break
                    now = time.monotonic()
                    if now >= t_dead:
                        self.timeouts += 1
                        if now - self._last_timeout_log > 2.0:
                            self._last_timeout_log = now
                            missing = [s for s in waiting if not self._got.get(s)]
                            self.log.warning(f"lockstep timeout at step {k}: no command from "
                                             f"{missing} within {timeout:g} s "
                                             f"({self.timeouts} timeouts so far)")
                        break
                    if stop.set:
                        break
            if stop.set:
                break
            self._step_apply(k, self._cmds)
            k += 1
        self.k = k

    def _drop_vanished_sources(self, k) -> bool:
        """Stop waiting for a lockstep source whose publisher has gone (the node died).

        Its last command then goes stale and decays (the actuation's stale path); the
        source is waited for again as soon as a publisher reappears (see _readd_sources).
        Returns True when nothing is left to wait for in this step.
        """
        dropped = False
        for source in list(self._waiting):
            if not self._got.get(source) and self.subs[source].get_publisher_count() < 1:
                self._waiting.discard(source)
                self._gone.add(source)
                self._need -= 1
                dropped = True
                self.log.warning(f"lockstep source {source!r} has no publisher any more at step "
                                 f"{k}: continuing without it (its command goes stale)")
        return dropped and self._need <= 0

    def _readd_sources(self, k):
        for source in list(self._gone):
            if self.subs[source].get_publisher_count() > 0:
                self._gone.discard(source)
                self._waiting.add(source)
                self.log.info(f"lockstep source {source!r} is back at step {k}")

    def _run_realtime(self):
        ex = self.spinner
        core = self.core
        stop = self._stop
        n_steps = self.n_steps
        period = self.period_ns * 1e-9
        margin = self.rt_margin_s
        lateness = self.lateness.add
        self._enter_realtime()
        self.log.info("running")
        t0 = time.perf_counter()
        try:
            self._realtime_loop(ex, core, stop, n_steps, period, margin, lateness, t0)
        finally:
            gc.enable()
        self.k = core.k

    def _enter_realtime(self):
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

    def _realtime_loop(self, ex, core, stop, n_steps, period, margin, lateness, t0):
        k = 0
        gc_every = max(1, int(round(1.0 / period)))     # about once a second
        gc_next = gc_every
        gcs = self.gc_stats = {"passes": 0, "collected": 0, "max_ms": 0.0}
        while not stop.set:
            deadline = t0 + k * period
            if k >= gc_next and deadline - time.perf_counter() > 0.0015:
                # The cyclic collector is off in the loop (no pauses at random ticks); collect
                # the young generation here, in a tick's slack, so that cycles made by rclpy
                # or the numerics do not accumulate over a long run.
                gc_next = k + gc_every
                tg = time.perf_counter()
                gcs["collected"] += gc.collect(1 if gcs["passes"] % 10 == 9 else 0)
                gcs["passes"] += 1
                gcs["max_ms"] = max(gcs["max_ms"], 1e3 * (time.perf_counter() - tg))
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
            if late > period:
                self.deadline_misses += 1
            if k > 0:
                cmds = self._cmds
                self._cmds = {}
                self._step_apply(k - 1, cmds)
            if n_steps is not None and k >= n_steps:
                break
            self.k = k
            fr = core.sensors(k, copy=False)
            self._publish_sensors(k, fr)
            k += 1


class _Diverged(Exception):
    def __init__(self, exc):
        self.exc = exc


def main(args=None):
    import rclpy
    from rclpy.signals import SignalHandlerOptions
    stop = install_stop_handlers()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    sim = None
    code = 0
    try:
        try:
            sim = SimNode(stop)
        except ParamError as exc:
            rclpy.logging.get_logger("rsra_simulator").error(f"refusing to start: {exc}")
            return EXIT_PARAM
        code = sim.run()
    except KeyboardInterrupt:
        code = 0
    finally:
        if sim is not None:
            sim.node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
