"""Two hosts on one machine: Linux network namespaces joined by a veth pair (no rclpy).

``rsra run --hil netns`` puts the rig (simulator + recorder) and the flight computer
(SAS + vibration controller) in two network namespaces the run creates::

    [rig ns]  veth "rsra-rig" 169.254.10.1/30  <-->  169.254.10.2/30 "rsra-fc"  [fc ns]

with the multicast range 224.0.0.0/4 routed onto the veth in each namespace (DDS discovery
announces itself by multicast; Fast DDS's unicast initial peers alone did not match the two
sides here, see docs/notes/hilnet.md).

The addresses are link-local (169.254.0.0/16) and exist only inside those namespaces:
neither namespace has any other interface than its loopback, so no packet can leave the
machine. Each node is started with ``ip netns exec NAME exe ...`` (``ip`` execs the node in
place, so its pid, process group and parent-death signal are those :mod:`orchestrate` set).

Ownership and clean-up. Names are ``rsra-hil-<pid>-<start>-<n>-{rig,fc}``: the creating
process's pid and its start time (``/proc/<pid>/stat`` field 22, so a recycled pid is not
mistaken for the owner) and a counter. They are removed

* by :meth:`HilLink.remove` (``finally`` of the run: normal end, Ctrl-C, SIGTERM, a node
  dying);
* by a reaper child (:func:`start_reaper`) that gets a parent-death signal and removes
  them when the owner is SIGKILLed;
* and, should both miss, by the next run: :func:`sweep_stale` removes every ``rsra-hil-``
  namespace whose owner is no longer alive.

Deleting a namespace deletes the veth end in it, and so the pair. Needs CAP_NET_ADMIN
(root): where a namespace cannot be made :class:`NetnsUnavailable` says why.
"""
from __future__ import annotations

import itertools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

__all__ = ["PREFIX", "HilLink", "NetnsUnavailable", "unavailable_reason", "create",
           "sweep_stale", "owned_namespaces", "write_profile", "start_reaper", "PROFILE_TEMPLATE"]

PREFIX = "rsra-hil-"
_NAME_RX = re.compile(r"^rsra-hil-(\d+)-(\d+)-(\d+)-(rig|fc)$")
_counter = itertools.count()
#: The shipped Fast DDS profile (UDP only, unicast discovery); see config/fastdds/.
PROFILE_TEMPLATE = "fastdds/hil_udp.xml"
_CAP_NET_ADMIN = 12
#: DDS discovery's multicast (SPDP 239.255.0.1) is routed onto the veth, the namespace's only
#: interface besides loopback, so it reaches the other host and nothing else.
MULTICAST = "224.0.0.0/4"


class NetnsUnavailable(RuntimeError):
    """Network namespaces cannot be made here (the reason is the message)."""


def _run(cmd: list[str], check: bool = True, timeout: float = 10.0) -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       timeout=timeout, stdin=subprocess.DEVNULL)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}): {p.stderr.strip()}")
    return p


def _start_time(pid: int) -> int | None:
    """Field 22 of /proc/<pid>/stat (clock ticks since boot), None if no such process."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            rest = f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    if rest[0] == "Z":
        return None
    return int(rest[19])


def unavailable_reason() -> str | None:
    """Why namespaces cannot be made here, or None (they can; tried, not assumed)."""
    if not sys.platform.startswith("linux"):
        return f"network namespaces are Linux-only (platform {sys.platform})"
    if shutil.which("ip") is None:
        return "the `ip` command (iproute2) is not installed"
    try:
        with open("/proc/self/status") as f:
            cap = next(int(ln.split()[1], 16) for ln in f if ln.startswith("CapEff:"))
    except (OSError, StopIteration, ValueError):
        cap = 0
    if not cap >> _CAP_NET_ADMIN & 1:
        return ("--hil netns needs CAP_NET_ADMIN (run as root, or grant it: "
                "`sudo setcap cap_net_admin,cap_sys_admin+ep` on the interpreter is not enough "
                "for `ip netns`; use sudo)")
    probe = f"{PREFIX}probe-{os.getpid()}"
    p = _run(["ip", "netns", "add", probe], check=False)
    if p.returncode != 0:
        return f"`ip netns add` failed: {p.stderr.strip() or p.returncode}"
    _run(["ip", "netns", "del", probe], check=False)
    return None


def owned_namespaces() -> list[str]:
    """Every namespace on this machine with the rsra-hil prefix."""
    p = _run(["ip", "netns", "list"], check=False)
    return [ln.split()[0] for ln in p.stdout.splitlines() if ln.startswith(PREFIX)]


def sweep_stale() -> list[str]:
    """Remove the ``rsra-hil-`` namespaces whose owner process is gone; returns their names."""
    removed = []
    for name in owned_namespaces():
        m = _NAME_RX.match(name)
        if m is None:
            if name.startswith(f"{PREFIX}probe-"):
                pid = int(name.rsplit("-", 1)[1])
                if _start_time(pid) is None:
                    _run(["ip", "netns", "del", name], check=False)
                    removed.append(name)
            continue
        pid, start = int(m.group(1)), int(m.group(2))
        if _start_time(pid) != start:
            _run(["ip", "netns", "del", name], check=False)
            removed.append(name)
    return removed


@dataclass(frozen=True)
class HilLink:
    """The two namespaces and the veth pair between them (all names and addresses)."""

    rig_ns: str
    fc_ns: str
    rig_if: str = "rsra-rig"
    fc_if: str = "rsra-fc"
    rig_addr: str = "169.254.10.1"
    fc_addr: str = "169.254.10.2"
    prefix_len: int = 30

    def exec_prefix(self, host: str) -> list[str]:
        """``ip netns exec NAME`` for ``host``.

        Parameters
        ----------
        host : str
            ``"rig"``; anything else is the flight computer.

        Returns
        -------
        list of str
        """
        return ["ip", "netns", "exec", self.rig_ns if host == "rig" else self.fc_ns]

    def _sides(self) -> tuple[tuple[str, str], tuple[str, str]]:
        """``((namespace, interface) of the rig, of the flight computer)``."""
        return ((self.rig_ns, self.rig_if), (self.fc_ns, self.fc_if))

    def set_up(self, up: bool) -> float:
        """Both veth ends up or down (the cable in or pulled); the multicast route restored on up.

        Parameters
        ----------
        up : bool
            Up (True) or down.

        Returns
        -------
        float
            ``time.monotonic()`` after the change.

        Raises
        ------
        RuntimeError
            An ``ip`` command failed.
        subprocess.TimeoutExpired
            One took more than 10 s.
        """
        state = "up" if up else "down"
        for ns, dev in self._sides():
            _run(["ip", "-n", ns, "link", "set", dev, state])
            if up:      # a link going down takes its routes with it
                _run(["ip", "-n", ns, "route", "replace", MULTICAST, "dev", dev])
        return time.monotonic()

    def set_rate(self, rate_bit_s: float) -> str:
        """A token-bucket limit of ``rate_bit_s`` each way (``tc qdisc tbf``).

        Burst: 10 ms of the rate, at least 4096 bytes (one 1500-byte frame plus headroom); the
        queue holds at most 20 ms of traffic (older packets are dropped, as a saturated link
        does).

        Parameters
        ----------
        rate_bit_s : float
            Rate [bit/s] (truncated to an integer for tc).

        Returns
        -------
        str
            The tc arguments used (recorded in run.json).

        Raises
        ------
        RuntimeError
            A ``tc`` command failed.
        subprocess.TimeoutExpired
            One took more than 10 s.
        """
        burst = max(int(rate_bit_s / 8 * 0.010), 4096)
        args = ["tbf", "rate", f"{int(rate_bit_s)}bit", "burst", str(burst), "latency", "20ms"]
        for ns, dev in self._sides():
            _run(["ip", "netns", "exec", ns, "tc", "qdisc", "replace", "dev", dev, "root", *args])
        return " ".join(args)

    def counters(self) -> dict[str, int]:
        """Bytes and packets the rig end sent (to the flight computer) and received [counts]."""
        p = _run(["ip", "-n", self.rig_ns, "-s", "-j", "link", "show", self.rig_if])
        st = json.loads(p.stdout)[0]["stats64"]
        out = {"rig_tx_bytes": st["tx"]["bytes"], "rig_rx_bytes": st["rx"]["bytes"],
               "rig_tx_packets": st["tx"]["packets"], "rig_rx_packets": st["rx"]["packets"],
               "rig_tx_dropped": st["tx"]["dropped"]}
        # packets the token bucket dropped (queue over its 20 ms), each way
        for (ns, dev), side in zip(self._sides(), ("rig", "fc")):
            q = _run(["ip", "netns", "exec", ns, "tc", "-s", "-j", "qdisc", "show", "dev", dev],
                     check=False)
            try:
                out[f"{side}_qdisc_drops"] = sum(int(d.get("drops", 0)) for d in json.loads(q.stdout))
            except (ValueError, TypeError):
                out[f"{side}_qdisc_drops"] = 0
        return out

    def describe(self) -> dict[str, Any]:
        """The link for run.json: the transport, the namespaces, interfaces and addresses."""
        return {"transport": "UDPv4 (Fast DDS, shared memory off)", **asdict(self)}

    def exists(self) -> bool:
        """Whether either namespace of the link still exists."""
        names = set(owned_namespaces())
        return self.rig_ns in names or self.fc_ns in names

    def remove(self) -> None:
        """Delete both namespaces (and so the veth pair); idempotent. Each is tried however
        the other's removal ended; a failure (a timed-out ``ip``) is raised after both.

        Raises
        ------
        RuntimeError
            Naming each namespace that could not be removed (the stale sweep of a later run
            removes it).
        """
        failed = []
        for ns in (self.rig_ns, self.fc_ns):
            try:
                _run(["ip", "netns", "del", ns], check=False)
            except (OSError, subprocess.SubprocessError) as exc:
                failed.append(f"{ns} ({type(exc).__name__}: {exc})")
        if failed:
            raise RuntimeError("cannot remove network namespace " + "; ".join(failed))


def create() -> HilLink:
    """Make the two namespaces and the veth pair, addresses up (sweeps stale ones first).

    Raises NetnsUnavailable when it cannot (no CAP_NET_ADMIN, no iproute2, not Linux).
    """
    reason = unavailable_reason()
    if reason:
        raise NetnsUnavailable(reason)
    sweep_stale()
    pid = os.getpid()
    base = f"{PREFIX}{pid}-{_start_time(pid)}-{next(_counter)}"
    link = HilLink(rig_ns=f"{base}-rig", fc_ns=f"{base}-fc")
    try:
        for ns in (link.rig_ns, link.fc_ns):
            _run(["ip", "netns", "add", ns])
            _run(["ip", "-n", ns, "link", "set", "lo", "up"])
        _run(["ip", "link", "add", link.rig_if, "netns", link.rig_ns, "type", "veth",
              "peer", "name", link.fc_if, "netns", link.fc_ns])
        for (ns, dev), addr in zip(link._sides(), (link.rig_addr, link.fc_addr)):
            _run(["ip", "-n", ns, "addr", "add", f"{addr}/{link.prefix_len}", "dev", dev])
            _run(["ip", "-n", ns, "link", "set", dev, "up"])
            _run(["ip", "-n", ns, "route", "replace", MULTICAST, "dev", dev])
    except BaseException:
        link.remove()
        raise
    return link


def write_profile(link: HilLink, template: Path, dest: Path) -> Path:
    """The shipped Fast DDS profile with this link's addresses, written to ``dest``.

    Parameters
    ----------
    link : HilLink
        Its ``rig_addr`` and ``fc_addr`` replace ``@RIG_ADDR@`` and ``@FC_ADDR@``.
    template : Path
        The profile template.
    dest : Path
        Written (overwritten).

    Returns
    -------
    Path
        ``dest``.

    Raises
    ------
    OSError
        The template cannot be read or ``dest`` written.
    """
    text = Path(template).read_text()
    dest.write_text(text.replace("@RIG_ADDR@", link.rig_addr).replace("@FC_ADDR@", link.fc_addr))
    return dest


def start_reaper(link: HilLink) -> subprocess.Popen:
    """A child that removes ``link``'s namespaces when this process dies (even SIGKILLed).

    It gets SIGTERM from the parent-death signal (or sees its parent change) and then
    deletes the namespaces; stop it normally with ``terminate()`` after
    :meth:`HilLink.remove`.

    Parameters
    ----------
    link : HilLink
        The namespaces to remove.

    Returns
    -------
    subprocess.Popen
        The reaper (``python -m rsra_tools.runs.netns reap``).
    """
    from rsra_tools.runs.orchestrate import spawn
    return spawn([sys.executable, "-m", "rsra_tools.runs.netns", "reap", str(os.getpid()),
                  link.rig_ns, link.fc_ns], stdin=subprocess.DEVNULL,
                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _reap(owner: int, names: list[str]) -> int:
    fired = []
    signal.signal(signal.SIGTERM, lambda *_: fired.append(1))
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # a Ctrl-C reaches the whole group
    while not fired and os.getppid() == owner:
        time.sleep(0.2)
    for ns in names:
        _run(["ip", "netns", "del", ns], check=False)
    return 0


if __name__ == "__main__":        # python -m rsra_tools.runs.netns reap OWNER NS...
    if len(sys.argv) >= 3 and sys.argv[1] == "reap":
        sys.exit(_reap(int(sys.argv[2]), sys.argv[3:]))
    sys.exit(2)
