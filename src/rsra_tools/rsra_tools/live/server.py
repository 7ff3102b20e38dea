"""The live view's server: a Foxglove WebSocket (foxglove-sdk) and the dashboard page (no ROS).

:class:`LiveServer` is fed either raw CDR messages as a node receives them
(:meth:`LiveServer.offer`, the ``rsra_live`` node) or the arrays of an in-process run
(:meth:`LiveServer.follow`, ``rsra run --inproc --live``). It never blocks its feeder: a
node's messages go into a bounded queue (a full queue drops the message and counts it); an
in-process run is read from its arrays by a thread that forwards the newest step's frame a
few tens of times a second (the steps in between are counted as dropped frames) while the
derived channels take every step. The WebSocket server itself keeps at most
``message_backlog_size`` messages per client and drops the oldest when a client does not
read, so a stalled client costs bounded memory.

Channels: the run's ROS topics with their ROS 2 schemas (``cdr`` encoding, ``ros2msg``
schema text, as in the bag) and the derived JSON topics of :mod:`.derived`. The log time of
every message is the simulation time of its step (as in the bag), so a live view and a bag
look the same in Foxglove.

Bad input: :func:`check_ports` raises :class:`PortInUse` naming the port; a malformed
client message is logged by the SDK and answered with a status message, and the connection
goes on.
"""
from __future__ import annotations

import logging
import os
import queue
import socket
import threading
import time
from importlib import resources
from typing import Any, cast

import numpy as np

from rsra_common import interfaces

from . import decode, derived as D

__all__ = ["LiveServer", "PortInUse", "check_ports", "free_port_pair", "STREAMED", "DERIVED_INPUTS", "ON_DEMAND",
           "SUBPROTOCOL", "dashboard_html"]

#: The WebSocket subprotocol of foxglove-sdk 0.30 (clients must offer it).
SUBPROTOCOL = "foxglove.sdk.v1"
#: The run topics streamed with their ROS 2 schemas (all but /clock).
STREAMED = {t: ty for t, ty in {**interfaces.TOPICS, **interfaces.STATION_TOPICS}.items() if t != interfaces.CLOCK}
#: What the derived channels are computed from: a node takes these from DDS all the time.
DERIVED_INPUTS = (interfaces.ACCEL, interfaces.TRUTH, interfaces.ROTOR_STATE, interfaces.CMD_VIBRATION, interfaces.CONTROLLER_STATUS)
#: The others are only displayed: a node subscribes to them while a client wants them
#: (every extra DDS reader costs the publisher, on the lockstep loop's critical path).
ON_DEMAND = tuple(t for t in STREAMED if t not in DERIVED_INPUTS)
#: Outgoing messages kept per client before the oldest is dropped (bounded memory).
BACKLOG = 512
#: Frames (and bytes) a node may queue for the server thread before new ones are dropped.
QUEUE_SIZE = 4096
QUEUE_BYTES = 4 << 20
#: Bound on the WebSocket server's stop [s] (a stalled client never completes its close).
STOP_TIMEOUT_S = 2.0
#: Niceness of the in-process follower thread (the loop gets the CPU first).
FOLLOW_NICE = 10
#: How often the in-process follower reads the run's arrays [s].
FOLLOW_PERIOD_S = 0.05

log = logging.getLogger("rsra.live")


class PortInUse(ValueError):
    """A port of the live view cannot be bound (names it)."""

    def __init__(self, host: str, port: int, what: str, reason: str):
        self.host, self.port = host, port
        super().__init__(f"{what} port {port} on {host} is not free ({reason})")


def check_ports(host: str, ports: dict) -> None:
    """Bind-and-release each ``{what: port}`` on ``host``; :class:`PortInUse` for the first
    one taken (before anything starts, so the run can refuse cleanly)."""
    for what, port in ports.items():
        if not 0 < int(port) < 65536:
            raise PortInUse(host, port, what, "out of range 1..65535")
        with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
            # as the servers bind (a closed connection's TIME_WAIT does not hold the port
            # for 60 s; a listening socket still does)
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                s.bind((host, int(port)))
            except OSError as exc:
                raise PortInUse(host, port, what, exc.strerror or str(exc)) from None


def free_port_pair(host: str = "127.0.0.1") -> int:
    """A port P with P and P+1 free on ``host`` (WebSocket and dashboard)."""
    for _ in range(200):
        with socket.socket() as s:
            s.bind((host, 0))
            p = s.getsockname()[1]
        if p >= 65534:
            continue
        try:
            with socket.socket() as a, socket.socket() as b:
                a.bind((host, p))
                b.bind((host, p + 1))
            return p
        except OSError:
            continue
    raise RuntimeError("no free port pair")


def dashboard_html(ws_port: int) -> bytes:
    """The self-contained dashboard page, told the WebSocket port."""
    text = resources.files(__package__).joinpath("dashboard.html").read_text()
    return text.replace("__RSRA_WS_PORT__", str(int(ws_port))).encode()


def _schemas() -> dict:
    """``{msgtype: ros2msg text}`` of the streamed topics (the bag's schema text)."""
    from rsra_tools.bag.typestore import repo_typestore
    store = repo_typestore()
    return {ty: store.generate_msgdef(ty, ros_version=2)[0] for ty in set(STREAMED.values())}


class LiveServer:
    """Foxglove WebSocket server + dashboard HTTP server for one run.

    Parameters
    ----------
    host : str
        Bind address (127.0.0.1 unless opened deliberately).
    port : int
        WebSocket port (Foxglove and the dashboard connect here).
    http_port : int or None
        Dashboard page port (the SDK's server does not serve HTTP); None: no page.
    duration_s, step_rate_hz : float
        For the progress figure.
    limits : sequence of 4 float, optional
        The controller's authority per channel [rad].
    backlog : int
        Per-client message backlog of the WebSocket server.
    queue_size : int
        Frames a node may queue for the server thread (and at most QUEUE_BYTES).
    name : str
        Server name given to ``foxglove.start_server``.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 8765, http_port: int | None = 8766, *,
                 duration_s: float = 0.0, step_rate_hz: float = 500.0, limits=None,
                 backlog: int = BACKLOG, queue_size: int = QUEUE_SIZE, name: str = "rsra-hil"):
        self.host, self.port, self.http_port = host, int(port), http_port
        self.duration_s, self.rate = float(duration_s), float(step_rate_hz)
        self.derived = D.Derived(limits)
        self._backlog, self._name = backlog, name
        self._q: queue.Queue = queue.Queue(maxsize=queue_size)
        self.frames_in = self.forwarded = self.dropped = self.steps_missed = 0
        self._last_step = -1
        self._qbytes = 0
        self._nice_threads = False
        self._clients: set = set()
        self._demand: dict = {}
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._threads: list = []
        self._server: Any = None
        self._http: Any = None
        self._finished = False

    # -- lifecycle ------------------------------------------------------------------------
    def start(self, nice: int = 0) -> "LiveServer":
        """Start the servers. ``nice`` > 0: from a thread at that niceness, so that every
        thread the server makes (the SDK's runtime, the queue's, the page's) inherits it
        while the caller's own threads keep theirs (Linux niceness is per thread)."""
        if nice <= 0:
            return self._start()
        err: list = []

        def niced():
            try:
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), int(nice))
            except (OSError, AttributeError):
                pass
            try:
                self._start()
            except BaseException as exc:  # noqa: BLE001 - re-raised in the caller
                err.append(exc)
        th = threading.Thread(target=niced, name="rsra-live-start")
        th.start()
        th.join()
        if err:
            raise err[0]
        return self

    def _start(self) -> "LiveServer":
        import foxglove
        from foxglove.websocket import Capability  # noqa: F401  (none advertised: read-only view)
        foxglove.set_log_level("INFO")
        self._ctx = foxglove.Context()
        schemas = _schemas()
        self._ch = {t: foxglove.Channel(t, schema=foxglove.Schema(name=ty, encoding="ros2msg",
                                                                   data=schemas[ty].encode()),
                                        message_encoding="cdr", context=self._ctx)
                    for t, ty in STREAMED.items()}
        for t, schema in D.DERIVED_TOPICS.items():
            self._ch[t] = foxglove.Channel(t, schema=schema, context=self._ctx)
        self._server = foxglove.start_server(
            name=self._name, host=self.host, port=self.port, context=self._ctx,
            server_listener=cast(Any, _Listener(self._clients, self._lock, self._demand)),
            message_backlog_size=self._backlog)
        if self.http_port is not None:
            self._start_http()
        self._spawn(self._drain)
        return self

    def close(self) -> dict:
        """Flush, publish the final status, stop the servers; returns the counters."""
        self._finished = True
        self._stop.set()
        for th in self._threads:
            th.join(timeout=5.0)
        self._drain_queue()
        if self._server is not None:
            for topic, msg in self.derived.flush():
                self._publish(topic, msg)
            self._publish(D.STATUS, self.status())
            time.sleep(0.2)           # let the last messages leave before the sockets close
            # The SDK's stop waits for every client's close handshake: a client that stopped
            # reading would hold it for ever, so it gets STOP_TIMEOUT_S.
            th = threading.Thread(target=self._server.stop, daemon=True, name="rsra-live-stop")
            th.start()
            th.join(STOP_TIMEOUT_S)
            if th.is_alive():
                log.warning("live: a client did not close within %.0f s; left to the exit",
                            STOP_TIMEOUT_S)
            self._server = None
        if self._http is not None:
            self._http.shutdown()
            self._http.server_close()
            self._http = None
        return self.counters()

    def counters(self) -> dict:
        """``frames_in`` offered, ``frames_forwarded`` sent to the WebSocket, ``frames_dropped``
        (queue full, or steps between two in-process frames), ``steps_missed`` (acceleration
        steps that never reached the server: lost in DDS or dropped)."""
        return {"frames_in": self.frames_in, "frames_forwarded": self.forwarded,
                "frames_dropped": self.dropped, "steps_missed": self.steps_missed}

    @property
    def ws_url(self) -> str:
        """The WebSocket URL, ``ws://host:port``."""
        return f"ws://{self.host}:{self.port}"

    @property
    def dashboard_url(self) -> str | None:
        """The dashboard page URL, or None without an HTTP port."""
        return None if self.http_port is None else f"http://{self.host}:{self.http_port}/"

    # -- feeding --------------------------------------------------------------------------
    def offer(self, topic: str, raw: bytes) -> bool:
        """A node's raw CDR message; never blocks (False: queue full, message dropped)."""
        self.frames_in += 1
        if self._qbytes + len(raw) > QUEUE_BYTES:
            self.dropped += 1
            return False
        try:
            self._q.put_nowait((topic, raw))
        except queue.Full:
            self.dropped += 1
            return False
        self._qbytes += len(raw)        # approximate across threads; only a bound
        return True

    def wanted(self, topic: str) -> bool:
        """Whether a WebSocket client is subscribed to ``topic`` now."""
        with self._lock:
            return self._demand.get(topic, 0) > 0

    def link(self, state: dict) -> None:
        """Publish the HIL link state (hook for ``--hil``: call on every link update)."""
        for topic, msg in self.derived.link(state):
            self._publish(topic, msg)

    def link_text(self, text) -> None:
        """The link state as JSON text (a ``std_msgs/String`` or a pipe frame); text that is
        not JSON is logged and ignored."""
        import json
        try:
            state = json.loads(text)
        except ValueError as exc:
            log.warning("live: link state is not JSON: %s", exc)
            return
        self.link(state if isinstance(state, dict) else {"state": state})

    def counters_text(self) -> str:
        """The closing line's counters (after :meth:`close`)."""
        c = self.counters()
        return (f"{c['frames_in']} frames in, {c['frames_forwarded']} forwarded, "
                f"{c['frames_dropped']} dropped (queue full), {c['steps_missed']} steps never "
                f"received")

    def follow(self, run) -> None:
        """Follow an in-process run's :class:`~rsra_tools.runs.inproc.RunArrays` as it fills
        (``run.steps`` rows valid), from a thread of lower priority (``FOLLOW_NICE``); call
        :meth:`close` when the loop ends."""
        self._nice_threads = True
        self._spawn(lambda: self._follow(run))
        self._nice_threads = False

    # -- internals ------------------------------------------------------------------------
    def _spawn(self, fn) -> None:
        def niced():
            try:        # Linux: niceness is per thread; the run's own thread keeps its own
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), FOLLOW_NICE)
            except (OSError, AttributeError):
                pass
            fn()
        th = threading.Thread(target=niced if self._nice_threads else fn, daemon=True,
                              name="rsra-live")
        th.start()
        self._threads.append(th)

    def _publish(self, topic: str, msg, log_time: int | None = None) -> None:
        ch = self._ch[topic]
        if isinstance(msg, dict):
            if log_time is None:
                log_time = int(round(self.derived.t * 1e9))
            ch.log(msg, log_time=log_time)
        else:
            ch.log(msg, log_time=log_time)

    def status(self) -> dict:
        """The ``/rsra/live/status`` message (step, progress, counters, clients)."""
        d = self.derived
        dur = self.duration_s
        t_done = (d.step + 1) / self.rate if d.step >= 0 else 0.0
        with self._lock:
            clients = len(self._clients)
        return {"step": d.step, "t": d.t, "duration_s": dur,
                "progress": min(t_done / dur, 1.0) if dur > 0 else 0.0,
                "switch_on_s": d.switch_on_s, **self.counters(), "clients": clients,
                "finished": self._finished}

    def _emit(self, msgs) -> None:
        for topic, msg in msgs:
            self._publish(topic, msg)
        if any(t == D.NREV_SENSED for t, _ in msgs):
            self._publish(D.STATUS, self.status())

    #: Most queued messages handled as one batch (the derived channels are vectorised).
    BATCH = 2000

    def _drain(self) -> None:
        while not self._stop.is_set():
            try:
                first = self._q.get(timeout=0.1)
            except queue.Empty:
                continue
            self._handle_batch([first] + self._take(self.BATCH - 1))

    def _take(self, n: int) -> list:
        items: list = []
        while len(items) < n:
            try:
                items.append(self._q.get_nowait())
            except queue.Empty:
                break
        return items

    def _drain_queue(self) -> None:
        while True:
            items = self._take(self.BATCH)
            if not items:
                return
            self._handle_batch(items)

    def _handle_batch(self, items: list) -> None:
        """Forward each message as received; decode the derived channels' inputs and feed
        them to :class:`.derived.Derived` once per batch and topic."""
        from rsra_common.cdr import CdrError, header_stamp_ns
        d = self.derived
        acc_k, acc_t, acc_y, tr_k, tr_t, tr_sp, tr_y, cmd_t, cmd_u = ([] for _ in range(9))
        a = np.empty(6)
        msgs: list = []
        for topic, raw in items:
            self._qbytes -= len(raw)
            try:
                stamp = header_stamp_ns(raw)
                self._publish(topic, raw, stamp)
                self.forwarded += 1
                if topic == interfaces.ACCEL:
                    step, _ = interfaces.accel_from_cdr(raw, a)
                    if step > self._last_step + 1:
                        self.steps_missed += step - self._last_step - 1
                    self._last_step = max(self._last_step, step)
                    acc_k.append(step)
                    acc_t.append(stamp * 1e-9)
                    acc_y.append(a.copy())
                elif topic == interfaces.TRUTH:
                    step, _, sp, y = decode.truth_from_cdr(raw)
                    tr_k.append(step)
                    tr_t.append(stamp * 1e-9)
                    tr_sp.append(sp)
                    tr_y.append(y)
                elif topic == interfaces.ROTOR_STATE:
                    _, _, az, om, nb = decode.rotor_from_cdr(raw)
                    msgs += d.rotor(stamp * 1e-9, az, om, nb)
                elif topic == interfaces.CMD_VIBRATION:
                    _, _, u = decode.command_from_cdr(raw)
                    cmd_t.append(stamp * 1e-9)
                    cmd_u.append(u)
                elif topic == interfaces.CONTROLLER_STATUS:
                    msgs += d.controller(stamp * 1e-9, decode.enabled_from_cdr(raw)[2])
            except (CdrError, ValueError) as exc:
                log.warning("live: ignored a %s message: %s", topic, exc)
        try:
            if tr_k and len({y.shape for y in tr_y}) == 1:
                msgs += d.truth(np.array(tr_k), np.array(tr_t), np.stack(tr_y), np.array(tr_sp))
            if acc_k:
                msgs += d.sensed(np.array(acc_k), np.array(acc_t), np.array(acc_y))
            if cmd_t:
                msgs += d.command(np.array(cmd_t), np.array(cmd_u))
        except ValueError as exc:        # e.g. out-of-order stamps from a restarted publisher
            log.warning("live: derived channels skipped a batch: %s", exc)
        self._emit(msgs)

    def _follow(self, run) -> None:
        """Read new rows of an in-process run: derived channels from every step, the ROS
        topics of the newest step only (one frame per period; the others are dropped)."""
        from .frames import StepFrames
        frames = StepFrames(run)
        d = self.derived
        done = 0
        period = run.period_ns * 1e-9
        while True:
            stopping = self._stop.is_set()
            n = run.steps
            if n > done:
                k = np.arange(done, n)
                t = k * period
                msgs = d.rotor(float(t[-1]), float(run.azimuth[n - 1]), float(run.omega[n - 1]),
                               run.n_blades)
                if run.vib_switched_on is not None and d.switch_on_s is None:
                    on = np.flatnonzero(run.vib_switched_on[done:n])
                    if len(on):
                        msgs += d.controller(float(t[on[0]]), True)
                if run.truth_samples is not None:
                    msgs += d.truth(k, t, run.truth_samples[done:n],
                                    period / run.truth_samples.shape[1])
                msgs += d.sensed(k, t, run.accel[done:n])
                if run.vibration is not None:
                    msgs += d.command(t, run.vibration[done:n])
                self.frames_in += n - done
                self.forwarded += 1
                self.dropped += n - done - 1
                for topic, raw in frames.frame(n - 1):
                    self._publish(topic, raw, (n - 1) * run.period_ns)
                self._emit(msgs)
                done = n
            if stopping:
                return
            self._stop.wait(FOLLOW_PERIOD_S)

    def _start_http(self) -> None:
        from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
        page = dashboard_html(self.port)

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self):  # noqa: N802 (http.server's name)
                if self.path.split("?")[0] in ("/", "/index.html"):
                    self.send_response(200)
                    self.send_header("Content-Type", "text/html; charset=utf-8")
                    self.send_header("Content-Length", str(len(page)))
                    self.send_header("Cache-Control", "no-store")
                    self.end_headers()
                    self.wfile.write(page)
                else:
                    self.send_error(404)

            def log_message(self, fmt, *args):
                log.debug("dashboard: " + fmt, *args)

        http = ThreadingHTTPServer((self.host, int(self.http_port or 0)), Handler)
        http.daemon_threads = True
        self._http = http
        th = threading.Thread(target=http.serve_forever, daemon=True, name="rsra-live-http")
        th.start()


class _Listener:
    """Counts the WebSocket clients subscribed (for the status channel) and the subscribers
    of each topic (``demand``: which display-only topics a node needs to take from DDS)."""

    def __init__(self, clients: set, lock, demand: dict):
        self._clients, self._lock, self._demand = clients, lock, demand

    def on_subscribe(self, client, channel) -> None:
        with self._lock:
            self._clients.add(client.id)
            self._demand[channel.topic] = self._demand.get(channel.topic, 0) + 1

    def on_unsubscribe(self, client, channel) -> None:
        with self._lock:
            self._demand[channel.topic] = max(self._demand.get(channel.topic, 0) - 1, 0)
