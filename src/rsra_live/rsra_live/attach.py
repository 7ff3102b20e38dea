"""The live view attached to a node (ROS shell): parameters, server, feed, counters.

Two hosts use it. The ``rsra_live`` node (``ros2 run rsra_live live_node``) makes its own
best-effort subscriptions and feeds an in-process server (:class:`LiveAttachment`). The
recorder (``rsra run --live``, ``live:=true``) hands the messages it already receives for
the bag to a server process of its own through a pipe (:class:`PipedLive`,
:mod:`rsra_tools.live.feed`), so the live view adds no DDS reader at all (every extra
matched reader costs each publisher a delivery per message on the lockstep loop's critical
path, which a separate viewer node paid in full: docs/notes/live.md) and shares no
interpreter lock with the bag.

Parameters (``prefix`` + name; the recorder uses the prefix ``live.``)
------------------------------------------------------------------------
port : int
    WebSocket port; 0 (the recorder's default) leaves the live view off.
host : str
    Bind address (default 127.0.0.1; anything else is logged as a deliberate opening).
http_port : int
    Dashboard page port (0: ``port + 1``; -1: no page).
duration_s, step_rate_hz : float
    The run's length and step rate (the progress figure).
authority_rad : str
    The controller's authority per channel, four numbers [rad] (blank: not shown).
link_topic : str
    The HIL link's state as JSON text on a ``std_msgs/msg/String`` topic, republished on
    ``/rsra/live/link``; blank: none.
nice : int
    Niceness of the server (default 10): on a busy machine the run gets the CPU first and
    the viewer loses frames (counted) instead.
idle : bool
    The recorder's server process at ``SCHED_IDLE`` (default true): it runs only on a CPU
    that no run process wants.
"""
from __future__ import annotations

__all__ = ["LiveAttachment", "PipedLive", "declare_live"]


def _limits(name: str, text: str):
    from rsra_common.node_common import ParamError
    if not text.strip():
        return None
    try:
        vals = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise ParamError(name, f"expected four numbers, got {text!r}") from None
    if len(vals) != 4 or not all(v > 0 for v in vals):
        raise ParamError(name, f"expected four positive numbers [rad], got {text!r}")
    return vals


def declare_live(node, prefix: str = "", default_port: int = 8765) -> dict | None:
    """Declare and check the live parameters on ``node`` (module docstring lists them).

    Parameters
    ----------
    node : rclpy.node.Node
        The host node.
    prefix : str
        Prefix of every parameter name (the recorder's is ``live.``).
    default_port : int
        Default of ``port`` (0 leaves the view off by default).

    Returns
    -------
    dict or None
        None when ``port`` is 0; else ``host``, ``port``, ``http`` (dashboard port, or None:
        no page), ``duration_s``, ``step_rate_hz``, ``limits`` (4 floats [rad] or None),
        ``link_topic``, ``nice``, ``idle``.

    Raises
    ------
    rsra_common.node_common.ParamError
        Naming the parameter: a wrong type or a value out of range (``port`` 0..65535,
        ``http_port`` -1..65535, ``duration_s`` >= 0, ``step_rate_hz`` > 0, ``nice``
        0..19), or an ``authority_rad`` that is not blank nor four positive numbers.
    """
    from rsra_common.node_common import declare
    p = prefix
    port = declare(node, p + "port", default_port, minimum=0, maximum=65535)
    cfg = {
        "host": declare(node, p + "host", "127.0.0.1"),
        "http_port": declare(node, p + "http_port", 0, minimum=-1, maximum=65535),
        "duration_s": declare(node, p + "duration_s", 0.0, minimum=0.0),
        "step_rate_hz": declare(node, p + "step_rate_hz", 500.0, minimum=0.0,
                                exclusive_minimum=True),
        "limits": _limits(p + "authority_rad", declare(node, p + "authority_rad", "")),
        "link_topic": declare(node, p + "link_topic", ""),
        "nice": declare(node, p + "nice", 10, minimum=0, maximum=19),
        "idle": declare(node, p + "idle", True),
    }
    if port == 0:
        return None
    cfg["port"] = port
    h = cfg.pop("http_port")
    cfg["http"] = port + 1 if h == 0 else (None if h < 0 else h)    # None: no page
    return cfg


def _announce(lg, host: str, port: int, http, served_by: str = "") -> None:
    """Log the URLs, and a deliberate opening beyond the loopback as a warning."""
    if host not in ("127.0.0.1", "localhost", "::1"):
        lg.warn(f"live: bound to {host}, not the loopback: the run's data is open to every "
                f"host that can reach port {port}" + (f" and {http}" if http else ""))
    lg.info(f"live: Foxglove WebSocket ws://{host}:{port} (subprotocol foxglove.sdk.v1)"
            + served_by)
    if http:
        lg.info(f"live: dashboard http://{host}:{http}/")


def _link_subscription(node, cfg: dict, on_text):
    """``link_topic`` (std_msgs/String, JSON text) into ``on_text``; None without one."""
    if not cfg["link_topic"]:
        return None
    from std_msgs.msg import String
    from rsra_common import interfaces
    return node.create_subscription(String, cfg["link_topic"], on_text, interfaces.qos("view"))


class LiveAttachment:
    """A started :class:`rsra_tools.live.server.LiveServer` fed by ``node``'s messages.

    ``offer(topic, raw)`` is the hot path (call it from the node's subscription callbacks):
    it forwards the derived channels' inputs always and a display-only topic only while a
    WebSocket client is subscribed to it; :meth:`poll` refreshes that set (call it when the
    node is idle, or every few hundred messages). Raises ``PortInUse`` naming the port.
    """

    def __init__(self, node, cfg: dict):
        from rsra_tools.live.server import DERIVED_INPUTS, ON_DEMAND, LiveServer, check_ports
        self._lg = node.get_logger()
        self._on_demand = ON_DEMAND
        host, port, http = cfg["host"], cfg["port"], cfg["http"]
        check_ports(host, {"live": port, **({"dashboard": http} if http else {})})
        self.server = LiveServer(host, port, http, duration_s=cfg["duration_s"],
                                 step_rate_hz=cfg["step_rate_hz"],
                                 limits=cfg["limits"]).start(nice=cfg["nice"])
        self._always = frozenset(DERIVED_INPUTS)
        self.taken = set(self._always)      # the topics offer() forwards now
        _announce(self._lg, host, port, http)
        _link_subscription(node, cfg, lambda m: self.server.link_text(m.data))

    def offer(self, topic: str, raw) -> None:
        """The hot path: forward ``node``'s raw message to the server if its topic is taken now.

        Parameters
        ----------
        topic : str
            The message's topic (derived-channel inputs always; display-only topics while a
            client wants them, as of the last :meth:`poll`).
        raw : bytes
            Its CDR bytes.
        """
        if topic in self.taken:
            self.server.offer(topic, raw)

    def poll(self) -> set:
        """Refresh the display-only topics a client wants; returns them."""
        want = {t for t in self._on_demand if self.server.wanted(t)}
        self.taken = set(self._always) | want
        return want

    def close(self, cpu_note: str = "") -> dict:
        """Stop the server and log its closing counters line (``live: stopped: ...``).

        Parameters
        ----------
        cpu_note : str
            Appended to the logged line.

        Returns
        -------
        dict
            The server's counters (:meth:`LiveServer.counters`).
        """
        c = self.server.close()
        self._lg.info(f"live: stopped: {self.server.counters_text()}{cpu_note}")
        return c


class PipedLive:
    """The live view in a child process fed through a pipe (the recorder's host).

    Same interface as :class:`LiveAttachment`; ``offer`` costs one non-blocking write (a
    full pipe drops the frame and counts it). Raises ``PortInUse`` naming the port, or
    ``RuntimeError`` with the server process's reason, before anything is fed."""

    def __init__(self, node, cfg: dict):
        from rsra_tools.live.feed import spawn
        self._lg = node.get_logger()
        host, port, http = cfg["host"], cfg["port"], cfg["http"]
        self.proc, self.feed = spawn({"host": host, "port": port, "http_port": http,
                                      "duration_s": cfg["duration_s"],
                                      "step_rate_hz": cfg["step_rate_hz"],
                                      "limits": cfg["limits"], "nice": cfg["nice"],
                                      "idle": cfg["idle"]})
        self.offer = self.feed.offer       # the hot path, without a Python frame in between
        _announce(self._lg, host, port, http, f", served by process {self.proc.pid}")
        _link_subscription(node, cfg, lambda m: self.feed.link(m.data))

    def poll(self) -> set:
        """No topics to refresh (every message goes down the pipe): an empty set."""
        return set()        # every message goes down the pipe; the server picks

    def close(self, cpu_note: str = "") -> dict:
        """Close the pipe and wait for the server to drain and stop (it logs its counters).

        The server is taken off ``SCHED_IDLE`` first; one not stopped within 15 s is killed
        (logged).

        Parameters
        ----------
        cpu_note : str
            Appended to the logged ``live: feed closed`` line.

        Returns
        -------
        dict
            ``frames_sent`` and ``frames_dropped_pipe`` of the feed.
        """
        import subprocess
        from rsra_tools.live.feed import wake
        sent, dropped = self.feed.sent, self.feed.dropped
        wake(self.proc.pid)     # off SCHED_IDLE: a busy machine must not hold up the stop
        self.feed.close()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self._lg.warn("live: the server process did not stop within 15 s; killed")
            self.proc.kill()
            self.proc.wait()
        self._lg.info(f"live: feed closed: {sent} frames sent, {dropped} dropped (pipe full)"
                      f"{cpu_note}")
        return {"frames_sent": sent, "frames_dropped_pipe": dropped}
