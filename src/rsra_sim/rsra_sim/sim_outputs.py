"""The simulator's publications: one reused message per topic, filled in place each step.

Per step k, :meth:`SimOutputs.publish_sensors` sends ``/clock`` (t_k), FuselageAccel,
FuselageState and RotorState (last: the controller's trigger), all stamped
``k * period_ns`` with ``step = k``, then the applied command and the truth of step k-1
(:meth:`~SimOutputs.flush_applied`: off the critical path, the peers compute meanwhile;
the order on each topic is unchanged). :meth:`~SimOutputs.publish_status` sends a
SimulatorStatus; :meth:`~SimOutputs.wait_acked` waits, bounded, for the readers'
acknowledgements at the end.

Fault injection (tests): no FuselageAccel from step ``drop_accel_k`` on, NaN accelerations
at step ``nan_accel_k`` (None = off).
"""
from __future__ import annotations

import math
import time
from array import array

from rsra_common.interfaces import (ACCEL, CLOCK, CMD_APPLIED as APPLIED, FUSELAGE_STATE,
                                    ROTOR_STATE, SIM_STATUS, STATION_ACCEL, STATION_TRUTH, TRUTH)

#: published with every step (the accelerations too, unless a fault drops them)
_SENSOR_COUNTED = (CLOCK, FUSELAGE_STATE, ROTOR_STATE)

__all__ = ["SimOutputs"]


class SimOutputs:
    """Publishers and messages of the simulator node.

    Parameters
    ----------
    node : rclpy.node.Node
        Creates the publishers.
    core : SimulatorCore
        Frame id, truth points, rotor speed and the stations of the run.
    period_ns : int
        Step period [ns]; step k is stamped ``k * period_ns``.
    drop_accel_k : int, optional
        Test hook: no accelerometer message from this step on.
    nan_accel_k : int, optional
        Test hook: the accelerometer message of this step carries NaN.
    """

    def __init__(self, node, core, period_ns: int, drop_accel_k: int | None = None,
                 nan_accel_k: int | None = None):
        from rosgraph_msgs.msg import Clock
        from rsra_msgs.msg import (FuselageAccel, FuselageState, RotorState, SimulatorStatus,
                                   SwashplateCommand, TruthAccel)
        from rsra_common import interfaces
        self.core = core
        self.period_ns = period_ns
        self.drop_accel_k = drop_accel_k
        self.nan_accel_k = nan_accel_k
        n = node
        qs = interfaces.qos("stream")
        # "stream": a recorder that falls behind must not lose /clock either (a keep-last 10
        # writer overwrote unacknowledged samples under CPU load); best-effort readers match.
        self.pub_clock = n.create_publisher(Clock, interfaces.CLOCK, interfaces.qos("stream"))
        self.pub_accel = n.create_publisher(FuselageAccel, interfaces.ACCEL, qs)
        self.pub_fus = n.create_publisher(FuselageState, interfaces.FUSELAGE_STATE, qs)
        self.pub_rotor = n.create_publisher(RotorState, interfaces.ROTOR_STATE, qs)
        self.pub_applied = n.create_publisher(SwashplateCommand, interfaces.CMD_APPLIED, qs)
        self.pub_status = n.create_publisher(SimulatorStatus, interfaces.SIM_STATUS, qs)
        # judging only: no controller subscribes to it (the recorder and analysis do)
        self.pub_truth = n.create_publisher(TruthAccel, interfaces.TRUTH, qs)
        self.msg_truth = TruthAccel()
        interfaces.fill_header(self.msg_truth, 0, core.frame_id)
        self.msg_truth.points = int(core.plant.truth_points)
        self.msg_truth.sample_period_s = core.dt / core.plant.truth_points
        self.msg_clock = Clock()
        self.msg_accel = FuselageAccel()
        self.msg_fus = FuselageState()
        self.msg_rotor = RotorState()
        self.msg_applied = SwashplateCommand()
        self.msg_status = SimulatorStatus()
        interfaces.fill_header(self.msg_accel, 0, core.frame_id)
        interfaces.fill_header(self.msg_fus, 0, "body")
        interfaces.fill_header(self.msg_rotor, 0, "rotor")
        interfaces.fill_header(self.msg_applied, 0, "swashplate")
        self.msg_applied.source = "applied"
        self.msg_rotor.omega = float(core.omega)
        self.msg_rotor.n_blades = int(core.n_blades)
        #: topic -> publisher (startup checks subscriber counts on them)
        self.topic_pub = {interfaces.CLOCK: self.pub_clock, interfaces.ACCEL: self.pub_accel,
                          interfaces.FUSELAGE_STATE: self.pub_fus, interfaces.ROTOR_STATE: self.pub_rotor,
                          interfaces.CMD_APPLIED: self.pub_applied, interfaces.SIM_STATUS: self.pub_status,
                          interfaces.TRUTH: self.pub_truth}
        #: (k, u) of the last applied step, published after the next step's sensors
        self.pending_applied = None
        #: distinct steps published per topic (a republished step 0 counts once, as the
        #: recorder keeps one copy): the analysis checks the bag against them
        self.stations = _StationOutputs(n, core, period_ns, qs) if core.stations else None
        if self.stations is not None:
            self.topic_pub.update(self.stations.topic_pub)
        self.published = {t: 0 for t in self.topic_pub}
        self._last_sensor_k = -1

    def _count_sensors(self, k: int, accel: bool) -> None:
        self._last_sensor_k = k
        p = self.published
        for t in _SENSOR_COUNTED:
            p[t] += 1
        if STATION_ACCEL in p:
            p[STATION_ACCEL] += 1
        if accel:
            p[ACCEL] += 1

    def publish_sensors(self, k: int, fr) -> None:
        """Step k's sensors from the core's frame ``fr``, then the pending applied command.

        Publishes /clock, the accelerometer (unless dropped from ``drop_accel_k`` on; NaN at
        ``nan_accel_k``), the fuselage state, the stations if any, then the rotor state.

        Parameters
        ----------
        k : int
            The step; stamps are ``k * period_ns``. A republished step counts once.
        fr : SensorFrame
            The core's measurements of step k.
        """
        stamp = k * self.period_ns
        sec, nsec = divmod(stamp, 1_000_000_000)
        c = self.msg_clock
        c.clock.sec = sec
        c.clock.nanosec = nsec
        self.pub_clock.publish(c)
        accel = self.drop_accel_k is None or k < self.drop_accel_k
        if k != self._last_sensor_k:
            self._count_sensors(k, accel)
        if accel:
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
        if self.stations is not None:       # before RotorState, the controllers' trigger
            self.stations.publish_sensors(k, fr)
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
        self.flush_applied()

    def flush_applied(self) -> None:
        """Publish the pending applied command and its step's truth (if any)."""
        p = self.pending_applied
        if p is not None:
            self.pending_applied = None
            self._publish_applied(*p)
            self._publish_truth(p[0])
            self.published[APPLIED] += 1
            self.published[TRUTH] += 1
            if self.stations is not None:
                self.stations.publish_truth(p[0])
                self.published[STATION_TRUTH] += 1

    def _publish_truth(self, k: int) -> None:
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

    def _publish_applied(self, k: int, u) -> None:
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

    def publish_status(self, k: int, clock_mode: str, rate_hz: float, lockstep_timeouts: int,
                       deadline_misses: int, rejected: int, stale: int, p99_us: float,
                       diverged: bool, message: str, command_age=(0, 0, 0), *,
                       final: bool = False, received: dict | None = None,
                       timing: dict | None = None) -> None:
        """Publish a SimulatorStatus stamped at step ``k`` (counts since the start).

        Parameters
        ----------
        k : int
            The step it is stamped at.
        clock_mode : str
            The loop's clock mode.
        rate_hz : float
            Step rate [Hz].
        lockstep_timeouts, deadline_misses, rejected, stale : int
            Event counts since the start.
        p99_us : float
            99th-percentile latency [us].
        diverged : bool
            Whether the run diverged.
        message : str
            Free text.
        command_age : sequence of 3 int
            Steps whose applied command was 0, 1, 2+ steps old.
        final : bool
            The run's last status.
        received : dict, optional
            Command topic -> distinct steps received.
        timing : dict, optional
            The real-time loop's figures, keys as the message fields ``wall_s`` ..
            ``rebase_lag_s`` (each cast to the field's type).

        Raises
        ------
        AttributeError
            If a ``timing`` key is not a SimulatorStatus field.
        """
        m = self.msg_status
        self.published[SIM_STATUS] += 1
        m.final = bool(final)
        m.published_topics = list(self.published)
        m.published_counts = [int(v) for v in self.published.values()]
        received = received or {}
        m.command_topics = list(received)
        m.command_counts = [int(v) for v in received.values()]
        for key, value in (timing or {}).items():
            setattr(m, key, type(getattr(m, key))(value))
        h = m.header.stamp
        h.sec, h.nanosec = divmod(k * self.period_ns, 1_000_000_000)
        m.step = k
        m.clock_mode = clock_mode
        m.step_rate_hz = float(rate_hz)
        m.lockstep_timeouts = lockstep_timeouts
        m.deadline_misses = deadline_misses
        m.rejected_commands = rejected
        m.stale_commands = stale
        m.latency_p99_us = p99_us
        m.command_age_0, m.command_age_1, m.command_age_2plus = (int(c) for c in command_age)
        m.diverged = diverged
        m.message = message
        self.pub_status.publish(m)

    def wait_acked(self, log, bound_s: float = 4.0) -> None:
        """Wait (bounded) until every reliable reader acknowledged everything published.

        A reader that fell behind (a recorder on a loaded machine) may still need
        repairs from the writers' histories; leaving before they are acknowledged would
        lose the end of the run. Acknowledgements come with the writers' heartbeat
        cycle, so this typically takes a fraction of a second; it never exceeds
        ``bound_s`` in total.

        Parameters
        ----------
        log : logger
            Gets a warning when the bound runs out or a publisher cannot wait (never raises).
        bound_s : float
            Total wait bound [s].
        """
        from rclpy.duration import Duration
        t0 = time.monotonic()
        deadline = t0 + bound_s
        extra = list(self.stations.topic_pub.values()) if self.stations is not None else []
        for pub in [self.pub_accel, self.pub_fus, self.pub_rotor, self.pub_applied,
                    self.pub_truth, *extra, self.pub_clock, self.pub_status]:
            left = deadline - time.monotonic()
            if left <= 0:
                log.warning(f"not every reader acknowledged within {bound_s:g} s")
                break
            try:
                pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
            except Exception as exc:  # noqa: BLE001 - best effort at exit; say why it failed
                log.warning(f"cannot wait for acknowledgements on {pub.topic_name}: {exc}")
            dt = time.monotonic() - t0
            if dt > 0.5 and pub is self.pub_status:
                log.info(f"waited {dt:.2f} s for the readers' acknowledgements")


class _StationOutputs:
    """The station accelerometers and their truth (elastic fuselage on only)."""

    def __init__(self, node, core, period_ns: int, qos):
        from rsra_msgs.msg import StationAccel, StationTruth
        from rsra_common import interfaces
        self.core = core
        self.period_ns = period_ns
        self.names = list(core.stations.names)
        self.pub_accel = node.create_publisher(StationAccel, interfaces.STATION_ACCEL, qos)
        self.pub_truth = node.create_publisher(StationTruth, interfaces.STATION_TRUTH, qos)
        self.msg_accel = StationAccel()
        self.msg_truth = StationTruth()
        self.topic_pub = {interfaces.STATION_ACCEL: self.pub_accel, interfaces.STATION_TRUTH: self.pub_truth}
        self._interfaces = interfaces

    def publish_sensors(self, k: int, fr) -> None:
        """Step k's station accelerometers."""
        self._interfaces.fill_station_accel(self.msg_accel, k, k * self.period_ns, self.names,
                                   fr.stations)
        self.pub_accel.publish(self.msg_accel)

    def publish_truth(self, k: int) -> None:
        """Step k's station truth (the core holds it until the next apply())."""
        st = self.core.stations
        self._interfaces.fill_station_truth(self.msg_truth, k, k * self.period_ns, self.names,
                                   st.samples, st.mean, self.core.dt / st.samples.shape[0])
        self.pub_truth.publish(self.msg_truth)
