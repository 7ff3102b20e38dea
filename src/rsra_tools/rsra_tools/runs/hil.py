"""``rsra run --hil netns``: the rig and the flight computer on two hosts (no rclpy).

The rig (simulator + recorder) and the flight computer (SAS + vibration controller or
HHC) each run in their own network namespace (:mod:`.netns`), joined by a veth pair;
DDS goes over UDP only (the shipped Fast DDS profile ``config/fastdds/hil_udp.xml``:
shared memory off). The options, all checked before any process or namespace starts:

``--hil {none,netns}``
    ``none`` (default): every node on this host, shared memory as usual.
``--link-fault down@T1:T2``
    The veth goes down at run time T1 and up again at T2 [s], ``0 <= T1 < T2 <= duration``.
    Run time is the wall time since the simulator reported ``running``: in real time that is
    the simulated time; in lockstep the simulated time at the fault depends on the graph's
    speed (the actual times are recorded in run.json).
``--link-rate R``
    A token-bucket limit (``tc qdisc tbf``) of R bit/s each way on the veth
    (``500k``, ``2M``, ``1.5e6``; k/M/G are 10^3/10^6/10^9).

What the run records (run.json ``hil``): the transport, the namespaces, interfaces and
addresses, the profile (path and text), the tc arguments, when the link actually went
down and up, and the bytes and packets that crossed the link while the simulator ran
(and per step); with ``--live``, the forwarding of the live view (``live_forward``).

``--live`` under ``--hil netns``: the live server runs in the rig's namespace, on that
namespace's 127.0.0.1; :mod:`.forward` listens on the host at ``--live-host`` on the same
two ports (held from before any node starts to the end of the run) and forwards each
connection into it, so the URLs the run prints work from the host.
"""
from __future__ import annotations

import argparse
import re
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from rsra_common.config import ConfigError

if TYPE_CHECKING:
    from .forward import ForwardProcess
    from .netns import HilLink

__all__ = ["HIL_MODES", "FC_NODES", "HilPlan", "HilSession", "plan_from_args",
           "parse_link_fault", "parse_link_rate", "add_arguments"]

HIL_MODES = ("none", "netns")
#: The nodes on the flight computer; the others (simulator, recorder) are on the rig.
FC_NODES = frozenset({"controller", "sas"})
_FAULT_RX = re.compile(r"^down@([0-9.eE+-]+):([0-9.eE+-]+)$")
_RATE_RX = re.compile(r"^([0-9.eE+-]+)\s*([kKmMgG]?)(?:bit)?(?:/s)?$")
_UNIT = {"": 1.0, "k": 1e3, "m": 1e6, "g": 1e9}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--hil``, ``--link-fault`` and ``--link-rate`` to ``rsra run``'s parser (one group).

    Parameters
    ----------
    parser : argparse.ArgumentParser
    """
    g = parser.add_argument_group("hardware in the loop across hosts (needs root)")
    g.add_argument("--hil", default="none", metavar="MODE",
                   help="none (default) | netns: rig and flight computer in two network "
                        "namespaces joined by a veth pair, DDS over UDP")
    g.add_argument("--link-fault", metavar="down@T1:T2",
                   help="take the veth down from run time T1 to T2 [s] (needs --hil netns)")
    g.add_argument("--link-rate", metavar="R",
                   help="limit the veth to R bit/s each way, e.g. 2M (tc tbf; --hil netns)")


def parse_link_fault(text: str, duration_s: float) -> tuple[float, float]:
    """The ``--link-fault`` option: when the veth goes down and comes up again.

    Parameters
    ----------
    text : str
        ``down@T1:T2``, run times in seconds.
    duration_s : float
        The run's duration [s].

    Returns
    -------
    (float, float)
        ``(T1, T2)`` [s].

    Raises
    ------
    ConfigError
        ``--link-fault``: not that form, or not ``0 <= T1 < T2 <= duration_s``.
    """
    m = _FAULT_RX.match(text.strip())
    if m is None:
        raise ConfigError("--link-fault", f"expected down@T1:T2 (seconds), got {text!r}")
    try:
        t1, t2 = float(m.group(1)), float(m.group(2))
    except ValueError:
        raise ConfigError("--link-fault", f"expected down@T1:T2 (seconds), got {text!r}") from None
    if not (t1 >= 0.0 and t2 > t1):
        raise ConfigError("--link-fault", f"needs 0 <= T1 < T2, got T1={t1:g} s, T2={t2:g} s")
    if t2 > duration_s:
        raise ConfigError("--link-fault", f"T2={t2:g} s is outside the run "
                                          f"(duration {duration_s:g} s)")
    return t1, t2


def parse_link_rate(text: str) -> float:
    """The ``--link-rate`` option: the token-bucket rate of the veth, each way.

    Parameters
    ----------
    text : str
        A rate in bit/s with an optional k/M/G suffix (10^3/10^6/10^9): ``500k``, ``2M``.

    Returns
    -------
    float
        The rate [bit/s].

    Raises
    ------
    ConfigError
        ``--link-rate``: not a finite rate > 0, or below 8 kbit/s (tc tbf cannot shape it).
    """
    m = _RATE_RX.match(str(text).strip())
    try:
        rate = float(m.group(1)) * _UNIT[m.group(2).lower()] if m else float("nan")
    except ValueError:
        rate = float("nan")
    if not rate > 0 or rate == float("inf"):
        raise ConfigError("--link-rate", f"must be a rate > 0 bit/s (e.g. 2M), got {text!r}")
    if rate < 8000:
        raise ConfigError("--link-rate", f"{rate:g} bit/s is below 8 kbit/s, which tc tbf "
                                         "cannot shape meaningfully")
    return rate


@dataclass(frozen=True)
class HilPlan:
    """The checked options (nothing started yet)."""

    mode: str = "none"
    fault: tuple[float, float] | None = None
    rate_bit_s: float | None = None

    @property
    def netns(self) -> bool:
        """Whether the mode is ``netns`` (two hosts)."""
        return self.mode == "netns"


def plan_from_args(args: argparse.Namespace, duration_s: float) -> HilPlan:
    """Check ``--hil``, ``--link-fault`` and ``--link-rate``.

    Parameters
    ----------
    args : argparse.Namespace
        ``rsra run``'s options (absent ones count as not given).
    duration_s : float
        The run's duration [s] (the fault must end within it).

    Returns
    -------
    HilPlan
        What to start; nothing is started here.

    Raises
    ------
    ConfigError
        Naming the option: an unknown mode, a bad fault or rate, a link option without
        ``--hil netns``, or ``--hil netns`` with ``--inproc``.
    """
    mode = getattr(args, "hil", None) or "none"
    if mode not in HIL_MODES:
        raise ConfigError("--hil", f"unknown mode {mode!r} (one of {', '.join(HIL_MODES)})")
    fault_text, rate_text = getattr(args, "link_fault", None), getattr(args, "link_rate", None)
    fault = parse_link_fault(fault_text, duration_s) if fault_text is not None else None
    rate = parse_link_rate(rate_text) if rate_text is not None else None
    if mode != "netns":
        for name, v in (("--link-fault", fault_text), ("--link-rate", rate_text)):
            if v is not None:
                raise ConfigError(name, "acts on the veth between the hosts: needs --hil netns")
    if mode == "netns" and getattr(args, "inproc", False):
        raise ConfigError("--hil", "netns runs the node graph on two hosts; not with --inproc")
    return HilPlan(mode, fault, rate)


@dataclass
class HilSession:
    """The namespaces of one run, from :meth:`start` to :meth:`close` (always call it).

    ``say`` prints progress. After :meth:`start`: :meth:`env` and :meth:`wrap` place each
    node; :meth:`tick` (called with the run time [s] from the watch loop) pulls and restores
    the link; :meth:`record` is the run.json ``hil`` section.
    """

    plan: HilPlan
    out: Path
    say: Callable[[str], object] = print
    link: HilLink | None = None
    reaper: subprocess.Popen | None = None
    profile: Path | None = None
    tc: str | None = None
    #: the link actions taken: ``{"link": "up"|"down", "planned_s", "run_time_s"}``
    events: list[dict[str, Any]] = field(default_factory=list)
    #: the link actions still due: ``(run time [s], up)``, in time order
    _pending: list[tuple[float, bool]] = field(default_factory=list)
    _c0: dict[str, int] | None = None
    _c1: dict[str, int] | None = None
    _t0: float = 0.0
    #: ``(host, port)``: forward the live view (ports P, P+1) from the host into the rig
    live: tuple[str, int] | None = None
    forward: ForwardProcess | None = None

    def start(self) -> "HilSession":
        """Create the namespaces and the veth, the reaper, the UDP-only profile, the rate
        limit and (with ``live``) the forwarder; returns ``self``.

        Raises
        ------
        NetnsUnavailable
            The namespaces cannot be made here (the caller exits 2 with the reason).
        ConfigError
            ``--live-port``: a live port was taken since the check.
        RuntimeError
            A namespace command or the forwarder failed to start.
        """
        from rsra_common.paths import config_dir
        from . import netns
        self.link = link = netns.create()   # NetnsUnavailable: the caller exits 2 with the reason
        self.reaper = netns.start_reaper(link)
        self.profile = netns.write_profile(link, Path(config_dir()) / netns.PROFILE_TEMPLATE,
                                           self.out / "fastdds_profile.xml")
        if self.plan.rate_bit_s is not None:
            self.tc = link.set_rate(self.plan.rate_bit_s)
        if self.plan.fault is not None:
            t1, t2 = self.plan.fault
            self._pending = [(t1, False), (t2, True)]
        self.say(f"hil netns: rig {link.rig_ns} ({link.rig_addr}) <-> flight computer "
                 f"{link.fc_ns} ({link.fc_addr}), DDS over UDP"
                 + (f", tc {self.tc}" if self.tc else ""))
        if self.live is not None:
            self._start_forward(*self.live)
        return self

    def _started(self) -> HilLink:
        """The link :meth:`start` made (RuntimeError before it)."""
        if self.link is None:
            raise RuntimeError("HilSession: start() first")
        return self.link

    def _start_forward(self, host: str, port: int) -> None:
        """The live view's ports on the host, forwarded to the rig's 127.0.0.1 (ConfigError
        naming the port if one was taken since the check)."""
        from . import forward
        rig_ns = self._started().rig_ns
        ports = {int(port): int(port), int(port) + 1: int(port) + 1}
        try:
            self.forward = forward.start(host, ports, self.out / "logs" / "live_forward.log",
                                         netns=rig_ns)
        except forward.PortBusy as exc:
            raise ConfigError("--live-port", str(exc)) from None
        self.say(f"hil netns: live view {host}:{port},{port + 1} on this host forwarded to "
                 f"127.0.0.1:{port},{port + 1} in {rig_ns}")

    def env(self, base: Mapping[str, str]) -> dict[str, str]:
        """The nodes' environment: ``base`` with the UDP-only profile and discovery beyond localhost.

        Parameters
        ----------
        base : mapping of str to str
            The environment to start from (copied, not changed).

        Returns
        -------
        dict of str to str
            With ``FASTDDS_DEFAULT_PROFILES_FILE`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``,
            without ``ROS_STATIC_PEERS`` and ``RMW_FASTRTPS_USE_QOS_FROM_XML``.
        """
        env = dict(base)
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(self.profile)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SUBNET"   # LOCALHOST would bind to lo only
        env.pop("ROS_STATIC_PEERS", None)                 # the profile names the peers
        env.pop("RMW_FASTRTPS_USE_QOS_FROM_XML", None)
        return env

    def wrap(self, node_name: str) -> list[str]:
        """The command prefix that runs node ``node_name`` on its host.

        Parameters
        ----------
        node_name : str
            A node of :data:`FC_NODES` (the flight computer), else the rig.

        Returns
        -------
        list of str
            ``ip netns exec NAME``.

        Raises
        ------
        RuntimeError
            Before :meth:`start`.
        """
        return self._started().exec_prefix("fc" if node_name in FC_NODES else "rig")

    def tick(self, t_run_s: float) -> None:
        """Called from the watch loop with the run time: due link actions happen now.

        The first call takes the link counters' baseline and fixes run time 0.

        Parameters
        ----------
        t_run_s : float
            Run time [s] (wall time since the simulator reported ``running``).

        Raises
        ------
        RuntimeError
            Before :meth:`start`, or an ``ip`` command that failed.
        """
        link = self._started()
        if self._c0 is None:
            self._t0 = time.monotonic() - t_run_s      # before the counters' subprocesses
            self._c0 = link.counters()
        while self._pending and t_run_s >= self._pending[0][0]:
            t_plan, up = self._pending.pop(0)
            t_done = link.set_up(up) - self._t0
            self.events.append({"link": "up" if up else "down", "planned_s": t_plan,
                                "run_time_s": round(t_done, 4)})
            self.say(f"  link {'up' if up else 'down'} at run time {t_done:.3f} s")

    def finished(self) -> None:
        """The simulator ended: the link counters for the run (before the stop traffic)."""
        if self.link is not None and self._c1 is None and self._c0 is not None:
            self._c1 = self.link.counters()

    def record(self, steps: int | None = None) -> dict[str, Any]:
        """The run.json ``hil`` section.

        Parameters
        ----------
        steps : int, optional
            The simulator's steps, for bytes per step (none without).

        Returns
        -------
        dict
            ``mode`` alone before :meth:`start`; else the link, profile, fault, rate, tc, link
            events, [``live_forward``], and the link counters over the run when measured.
        """
        d: dict[str, Any] = {"mode": self.plan.mode}
        if self.link is None:
            return d
        d.update(self.link.describe())
        d["profile_file"] = str(self.profile)
        d["profile"] = self.profile.read_text() if self.profile else None
        d["link_fault"] = list(self.plan.fault) if self.plan.fault else None
        d["link_rate_bit_s"] = self.plan.rate_bit_s
        d["tc"] = self.tc
        d["link_events"] = list(self.events)
        if self.forward is not None:
            d["live_forward"] = self.forward.describe()
        if self._c0 is not None and self._c1 is not None:
            crossed = {k: self._c1[k] - self._c0[k] for k in self._c0}
            d["link_counters"] = crossed
            if steps:
                d["bytes_per_step"] = {"rig_to_fc": crossed["rig_tx_bytes"] / steps,
                                       "fc_to_rig": crossed["rig_rx_bytes"] / steps,
                                       "steps": steps}
        return d

    def close(self) -> None:
        """Stop the live forwarder, remove the namespaces and the veth (idempotent; every
        exit path calls it)."""
        if self.forward is not None:
            self.forward.stop()
        if self.link is not None:
            try:
                self.link.remove()
            except RuntimeError as exc:     # both were tried; a later run's sweep retries
                self.say(f"hil netns: {exc}")
        if self.reaper is not None:
            self.reaper.terminate()
            try:
                self.reaper.wait(5.0)
            except subprocess.TimeoutExpired:
                self.reaper.kill()
