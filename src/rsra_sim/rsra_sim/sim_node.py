"""RSRA hover simulator node ``rsra_simulator`` (``ros2 run rsra_sim sim_node``).

The ROS shell around :class:`rsra_sim.simulation.SimulatorCore`. Per step k it publishes, in
this order, ``/clock`` (t_k), FuselageAccel, FuselageState and RotorState (last: the
controller's trigger), all stamped ``k * period_ns`` with ``step = k``; the mixed command of
step k goes out on ``/rsra/swashplate/applied`` (source "applied", the u held over step k)
right after step k+1's sensors, with the truth of step k; every ``status_period_steps``, plus
once at the end, a SimulatorStatus.

This module only reads the parameters, builds the core and wires the parts, each readable
alone: :mod:`rsra_sim.sim_intake` (the command subscriptions and their checks),
:mod:`rsra_sim.sim_outputs` (the publications), :mod:`rsra_sim.sim_loops` (one loop per clock
mode).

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
missed % at the end. A tick later than ``realtime_rebase_lag_s`` (50 ms; 0: never) restarts
the schedule from itself instead of catching up (counted in the status ``rebases``); a late
tick waits at most ``realtime_catch_up_wait_s`` for its commands.

Counts: every status carries the distinct steps published on each of the simulator's topics
and received on each command topic, its wall time, the catch-up and lag figures; the last
(``final``) one carries the run's totals, which the analysis checks the bag against.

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

import math
import sys
import time

from rsra_common.interfaces import parse_topic_counts
from rsra_common.node_common import (EXIT_DIVERGED, EXIT_PARAM, EXIT_STARTUP, ParamError,
                                     config_path, declare, install_stop_handlers)

from .node_params import load_settings_param
from .sim_intake import CommandIntake
from .sim_loops import Diverged, LockstepLoop, RealtimeLoop, StartupTimeout
from .sim_outputs import SimOutputs

CLOCK_MODES = ("lockstep", "realtime")


class SimNode:
    """Owns an rclpy Node; :meth:`run` is the whole life of the simulator.

    Parameters
    ----------
    stop : stop flag
        From ``install_stop_handlers``; a set flag ends the run (or the startup wait).

    Raises
    ------
    ParamError
        If a node parameter, the model file or the simulator settings it names is refused.
    """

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
        from rsra_common.interfaces import (SOURCES, SENSOR_TOPICS, CLOCK, CMD_APPLIED, SIM_STATUS,
                                            TRUTH, STATION_TOPICS)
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
        published = set(SENSOR_TOPICS) | {CLOCK, CMD_APPLIED, SIM_STATUS, TRUTH} | set(STATION_TOPICS)
        try:
            self.wait_for = parse_topic_counts(wfs, published)
        except ValueError as exc:
            raise ParamError("wait_for_subscribers", str(exc)) from None
        self.overrides_yaml = declare(n, "overrides_yaml", "")
        self.fault_drop_accel_after_s = declare(n, "fault_drop_accel_after_s", -1.0)
        self.fault_nan_accel_at_s = declare(n, "fault_nan_accel_at_s", -1.0)
        self.rt_priority = declare(n, "realtime_priority", 10, minimum=0, maximum=99)
        self.rt_margin_s = declare(n, "realtime_spin_margin_s", 0.0005, minimum=0.0,
                                   maximum=0.1)
        # a late tick waits up to this for the commands it applies (0: the old burst)
        self.catch_up_wait_s = declare(n, "realtime_catch_up_wait_s", 0.002, minimum=0.0,
                                       maximum=0.1)
        # a tick later than this restarts the schedule (counted) instead of a catch-up
        self.rebase_lag_s = declare(n, "realtime_rebase_lag_s", 0.05, minimum=0.0,
                                    maximum=10.0)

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
        from rsra_common import interfaces
        from rsra_common.fastspin import SubscriptionSpinner
        n = self.node
        self.out = SimOutputs(n, self.core, self.period_ns, self.drop_accel_k, self.nan_accel_k)
        self.intake = CommandIntake(self.clock_mode == "lockstep", self.lockstep_sources,
                                    self.period_ns, self.log)
        self.intake.subscribe(n, interfaces.qos("data"))
        need = dict(self.wait_for)
        if "sas" in self.lockstep_sources:
            need[interfaces.FUSELAGE_STATE] = max(need.get(interfaces.FUSELAGE_STATE, 0), 1)
        if "vibration_controller" in self.lockstep_sources:
            need[interfaces.ROTOR_STATE] = max(need.get(interfaces.ROTOR_STATE, 0), 1)
        self.need_subscribers = need
        self.executor = SingleThreadedExecutor(context=n.context)
        self.executor.add_node(n)
        # hot path: wait on the two command subscriptions only (parameter services etc. are
        # served by executor.spin_once(0) with each status message)
        self.spinner = SubscriptionSpinner(n, list(self.intake.subs.values()), self.executor)
        # sim time without subscribing to our own /clock
        ts = getattr(n, "_time_source", None)
        if ts is not None and getattr(ts, "_clock_sub", None) is not None:
            n.destroy_subscription(ts._clock_sub)
            ts._clock_sub = None
        self._time_source = ts if (ts is not None and ts.ros_time_is_active) else None

    def _make_loop(self):
        args = (self.core, self.out, self.intake, self.spinner, self.executor, self._stop)
        kw = dict(n_steps=self.n_steps, status_period_steps=self.status_period_steps,
                  rate_hz=self.rate, time_source=self._time_source, log=self.log)
        if self.clock_mode == "lockstep":
            return LockstepLoop(*args, lockstep_timeout_s=self.lockstep_timeout_s,
                                startup_timeout_s=self.startup_timeout_s, **kw)
        return RealtimeLoop(*args, rt_priority=self.rt_priority, rt_margin_s=self.rt_margin_s,
                            catch_up_wait_s=self.catch_up_wait_s,
                            rebase_lag_s=self.rebase_lag_s, **kw)

    # -- startup --------------------------------------------------------------------------
    def _missing(self):
        from rsra_common.interfaces import SOURCES
        topic_of = {v: k for k, v in SOURCES.items()}
        miss = []
        for s in self.lockstep_sources:
            if self.intake.subs[s].get_publisher_count() < 1:
                miss.append(f"a publisher of {topic_of[s]} (source {s!r})")
        for topic, count in sorted(self.need_subscribers.items()):
            have = self.out.topic_pub[topic].get_subscription_count()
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

    # -- the run --------------------------------------------------------------------------
    def run(self) -> int:
        """Wait for the peers, run the clock loop, publish the final status; the exit code.

        Returns
        -------
        int
            0 (finished or interrupted), ``EXIT_STARTUP`` (peers not ready within the
            startup timeout) or ``EXIT_DIVERGED`` (final status sent with ``diverged``).
        """
        self._create_entities()
        loop = self._make_loop()
        t_end = time.monotonic() + self.startup_timeout_s
        self.log.info(f"waiting for peers ({self.clock_mode}, {self.rate:g} Hz, lockstep "
                      f"sources {self.lockstep_sources}, subscribers {self.need_subscribers})")
        try:
            self._wait_ready(t_end)
            self.log.info("ready")
            wall0 = time.monotonic()
            if isinstance(loop, LockstepLoop):
                loop.run(t_end)
            else:
                loop.run()
        except StartupTimeout as exc:
            self.log.error(str(exc))
            return EXIT_STARTUP
        except KeyboardInterrupt:
            self.log.info("interrupted before start")
            return 0
        except Diverged as d:
            msg = str(d.exc)
            self.log.error(f"DIVERGED: {msg}")
            self.out.flush_applied()
            loop.publish_status(diverged=True, message=msg, final=True)
            self.out.wait_acked(self.log)
            self.log.info("finished (diverged): " + loop.summary(time.monotonic() - wall0))
            return EXIT_DIVERGED
        wall = time.monotonic() - wall0
        self.out.flush_applied()
        summary = loop.summary(wall)
        loop.publish_status(message=("interrupted: " if self._stop.set else "finished: ")
                            + summary, final=True)
        # Logged at the end of the loop (its wall stamp times the run), then the bounded
        # wait for the readers' acknowledgements.
        self.log.info(("interrupted: " if self._stop.set else "finished: ") + summary)
        self.out.wait_acked(self.log)
        return 0


def main(args=None):
    """Entry point of ``rsra_simulator``: build the node, run it, shut rclpy down.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init``.

    Returns
    -------
    int
        The exit code: ``EXIT_PARAM`` if a parameter is refused, else :meth:`SimNode.run`'s
        (0 on Ctrl-C).
    """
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
