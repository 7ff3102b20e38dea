"""Start, watch and stop the node graph as separate processes (no ros2 launch needed).

Each node runs from the same executable ``ros2 run`` uses
(``<prefix>/lib/<pkg>/<exe>`` on ``AMENT_PREFIX_PATH``), in its own process
group, with its output in ``<out>/logs/<node>.log``, on an isolated DDS domain
with localhost discovery. Readiness is a node's own "ready" log line, never a
sleep. Shutdown is SIGINT, a bounded wait, then SIGTERM and SIGKILL.

Nothing is left behind:

* every child gets a parent-death signal (``prctl(PR_SET_PDEATHSIG, SIGTERM)``
  in the child before exec), so the nodes stop (and the recorder closes its bag)
  even when the orchestrator is SIGKILLed; the nodes also watch their parent
  themselves (:mod:`rsra_common.procwatch`), which covers other launchers;
* :func:`stop_signals` turns SIGTERM and SIGHUP into the same
  KeyboardInterrupt as Ctrl-C, so ``finally`` blocks stop the graph; later
  signals during that bounded teardown are ignored rather than abort it.
"""
from __future__ import annotations

from collections.abc import Mapping
import contextlib
import ctypes
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["find_executable", "isolated_env", "NodeProcess", "NodeDied", "pick_domain_id",
           "release_domain_id", "DomainsBusy",
           "die_with_parent", "spawn", "stop_all", "stop_signals"]

_PR_SET_PDEATHSIG = 1


def _load_prctl():
    try:
        return ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None


# Resolved in the parent at import: the child (between fork and exec) only calls it.
_PRCTL = _load_prctl() if sys.platform.startswith("linux") else None


def die_with_parent(sig: int = signal.SIGTERM) -> None:
    """``preexec_fn``: the child gets ``sig`` when the thread that started it dies.

    Linux only (a no-op elsewhere). Start children from the main thread: the signal
    follows the creating *thread*, not the process.

    Parameters
    ----------
    sig : int
        The parent-death signal (``PR_SET_PDEATHSIG``).
    """
    if _PRCTL is not None:
        _PRCTL(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)


def spawn(cmd, **kwargs) -> subprocess.Popen:
    """``subprocess.Popen`` in a new session that dies with this process (see module doc).

    Parameters
    ----------
    cmd : list of str
    **kwargs
        To ``Popen``; ``start_new_session`` defaults to True, on Linux ``preexec_fn`` to
        :func:`die_with_parent`. ``Popen``'s errors (OSError) pass through.
    """
    kwargs.setdefault("start_new_session", True)
    if sys.platform.startswith("linux"):
        kwargs.setdefault("preexec_fn", die_with_parent)
    return subprocess.Popen(cmd, **kwargs)


@contextlib.contextmanager
def stop_signals(signals=(signal.SIGTERM, signal.SIGHUP)):
    """Within the block, ``signals`` and SIGINT raise KeyboardInterrupt once (like Ctrl-C).

    Later ones, and a second Ctrl-C, are ignored so the bounded teardown in ``finally``
    completes; old handlers restored on exit. Off the main thread: no change, yields None.

    Parameters
    ----------
    signals : tuple of int

    Yields
    ------
    list of int or None
        The signal that fired, if any.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = []

    def handler(signum, frame):
        if fired:
            print(f"(signal {signum} ignored: stopping the nodes, bounded)", file=sys.stderr)
            return
        fired.append(signum)
        raise KeyboardInterrupt(f"signal {signum}")

    all_sigs = (signal.SIGINT, *signals)
    old = {s: signal.signal(s, handler) for s in all_sigs}
    try:
        yield fired
    finally:
        for s, h in old.items():
            signal.signal(s, h)


class NodeDied(RuntimeError):
    """A node exited while the graph needed it; carries the node name, exit code and log tail."""

    def __init__(self, name: str, code: int | None, tail: str):
        self.name, self.code, self.tail = name, code, tail
        super().__init__(f"node {name} exited with code {code}")


def find_executable(package: str, executable: str) -> Path:
    """Resolve ``package``/``executable`` as ``ros2 run`` does (AMENT_PREFIX_PATH).

    Parameters
    ----------
    package, executable : str
        Looked up as ``PREFIX/lib/PACKAGE/EXECUTABLE``, first prefix first.

    Raises
    ------
    FileNotFoundError
        No such executable file on AMENT_PREFIX_PATH.
    """
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if not prefix:
            continue
        p = Path(prefix) / "lib" / package / executable
        if p.is_file() and os.access(p, os.X_OK):
            return p
    raise FileNotFoundError(f"executable {package}/{executable} not found on AMENT_PREFIX_PATH "
                            f"(source scripts/env.sh, or install/setup.bash of a built workspace)")


#: Domain ids 1..101: valid for Fast DDS on Linux without colliding with the ephemeral port
#: range (0 is the default domain, which other tools use).
DOMAIN_FIRST, DOMAIN_COUNT = 1, 101


def domain_range() -> tuple[int, int]:
    """``(first, count)``: ``RSRA_DOMAIN_RANGE`` ("first:count", a slice of 1..101 given to
    each of several concurrent test workers), else the whole of 1..101."""
    text = os.environ.get("RSRA_DOMAIN_RANGE", "")
    if not text:
        return DOMAIN_FIRST, DOMAIN_COUNT
    try:
        first, count = (int(v) for v in text.split(":"))
    except ValueError:
        first = count = 0
    if not (DOMAIN_FIRST <= first and count >= 1
            and first + count <= DOMAIN_FIRST + DOMAIN_COUNT):
        raise ValueError(f"RSRA_DOMAIN_RANGE={text!r}: expected 'first:count' within "
                         f"{DOMAIN_FIRST}..{DOMAIN_FIRST + DOMAIN_COUNT - 1}")
    return first, count


#: Lock files, one per domain id, held by the run that picked it (released at its exit).
DOMAIN_LOCK_DIR = Path("/tmp/rsra-domains")
_HELD: dict[int, int] = {}       # domain id -> the open, locked file descriptor


class DomainsBusy(RuntimeError):
    """Every domain id in the range is held by another run on this machine."""


def _try_lock(domain: int) -> bool:
    import fcntl
    DOMAIN_LOCK_DIR.mkdir(mode=0o1777, exist_ok=True)
    fd = os.open(DOMAIN_LOCK_DIR / f"{domain}.lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return False
    _HELD[domain] = fd
    return True


def pick_domain_id() -> int:
    """A DDS domain id in :func:`domain_range` that no other run on this machine holds.

    The id's lock file (:data:`DOMAIN_LOCK_DIR`) is held until :func:`release_domain_id` or
    the end of this process, so concurrent runs never share a domain (cross-talk: a run's
    intake would take another run's commands). The search starts at a pseudo-random id.

    Raises
    ------
    DomainsBusy
        When every id in the range is held.
    """
    first, count = domain_range()
    start = (os.getpid() * 7919 + int(time.time() * 1000)) % count
    for i in range(count):
        domain = first + (start + i) % count
        if domain in _HELD or _try_lock(domain):
            return domain
    raise DomainsBusy(f"every DDS domain id in {first}..{first + count - 1} is held by another "
                      f"run on this machine (lock files in {DOMAIN_LOCK_DIR}); set "
                      "RSRA_DOMAIN_RANGE or --domain-id")


def release_domain_id(domain: int) -> None:
    """Give back a domain id taken by :func:`pick_domain_id` (no-op if not held).

    Parameters
    ----------
    domain : int
    """
    fd = _HELD.pop(domain, None)
    if fd is not None:
        os.close(fd)


def isolated_env(domain_id: int) -> dict:
    """A copy of ``os.environ`` for a node graph of its own on DDS domain ``domain_id``.

    Discovery on localhost only, Fast DDS by default, unbuffered output, no colour, one BLAS
    thread unless set, the one-host profile (:func:`with_one_host_profile`).

    Parameters
    ----------
    domain_id : int
        ``ROS_DOMAIN_ID``.
    """
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_LOCALHOST_ONLY", None)   # deprecated in Kilted; the range above replaces it
    env.pop("ROS_STATIC_PEERS", None)
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env["PYTHONUNBUFFERED"] = "1"
    # small matrices: a BLAS thread pool per node only contends for the cores (scripts/env.sh)
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    env["RCUTILS_COLORIZED_OUTPUT"] = "0"
    return with_one_host_profile(env)


def with_one_host_profile(env: dict) -> dict:
    """``env`` with FASTDDS_DEFAULT_PROFILES_FILE at the shipped one-host profile
    (``config/fastdds/one_host.xml``: the writers' heartbeat at 100 ms, so the end-of-run
    acknowledgement wait is short) unless the caller set one; changed in place, returned."""
    from rsra_common.paths import config_dir
    p = config_dir() / "fastdds" / "one_host.xml"
    if not env.get("FASTDDS_DEFAULT_PROFILES_FILE") and p.is_file():
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(p)
    return env


def one_host_env(environ: Mapping[str, str]) -> dict[str, str]:
    """The environment a one-host node graph adds to ``environ`` for DDS.

    Parameters
    ----------
    environ : mapping
        The caller's environment (not changed).

    Returns
    -------
    dict
        ``{"FASTDDS_DEFAULT_PROFILES_FILE": path}`` of the shipped one-host profile, or of
        the caller's own when ``environ`` sets one; empty when neither exists. The launch
        file passes it to every node as ``additional_env``.
    """
    caller = {k: v for k, v in environ.items() if k == "FASTDDS_DEFAULT_PROFILES_FILE" and v}
    return with_one_host_profile(caller)


@dataclass
class NodeProcess:
    """One node process with its log file."""

    name: str
    package: str
    executable: str
    args: list[str] = field(default_factory=list)
    log_dir: Path = Path(".")
    popen: subprocess.Popen | None = None
    #: Command prefix, e.g. ``ip netns exec NAME`` (it execs the node in place: same pid).
    wrap: list[str] = field(default_factory=list)
    #: SCHED_FIFO priority given to the process right after it starts (0: normal); the
    #: threads it creates later (its DDS threads) inherit it, across an exec too
    rt_priority: int = 0
    rt_note: str = ""

    @property
    def log_path(self) -> Path:
        """The node's log file, ``log_dir/NAME.log``."""
        return Path(self.log_dir) / f"{self.name}.log"

    def start(self, env: dict) -> "NodeProcess":
        """Start the node (wrapped by ``wrap``), output to :attr:`log_path`; returns ``self``.

        ``rt_priority`` > 0: SCHED_FIFO, or normal priority where refused (``rt_note`` says).

        Parameters
        ----------
        env : dict
            The node's environment.

        Raises
        ------
        FileNotFoundError
            The executable is not on AMENT_PREFIX_PATH (:func:`find_executable`).
        """
        exe = find_executable(self.package, self.executable)
        Path(self.log_dir).mkdir(parents=True, exist_ok=True)
        with open(self.log_path, "wb") as log:
            self.popen = spawn([*self.wrap, str(exe), *self.args], stdout=log, stderr=subprocess.STDOUT,
                               stdin=subprocess.DEVNULL, env=env)
        if self.rt_priority > 0:
            try:
                os.sched_setscheduler(self.popen.pid, os.SCHED_FIFO,
                                      os.sched_param(self.rt_priority))
                self.rt_note = f"SCHED_FIFO {self.rt_priority}"
            except (AttributeError, OSError) as exc:   # no CAP_SYS_NICE: normal priority
                self.rt_note = f"normal priority (SCHED_FIFO {self.rt_priority}: {exc})"
        return self

    def log_text(self) -> str:
        """The node's log so far (empty when it cannot be read)."""
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def tail(self, lines: int = 20) -> str:
        """The last ``lines`` lines of the node's log, joined.

        Parameters
        ----------
        lines : int
        """
        return "\n".join(self.log_text().splitlines()[-lines:])

    @property
    def returncode(self) -> int | None:
        """The exit code once the node has exited (reaping it, see :meth:`_reap`), else None."""
        if self.popen is None:
            return None
        return self._reap() if self._exited() else None

    def alive(self) -> bool:
        """Whether the node was started and its group leader has not exited."""
        return self.popen is not None and not self._exited()

    def _exited(self) -> bool:
        """The group leader has exited. It is not reaped here: as a zombie its pid, the
        group's id, cannot be reused, so the group can still be signalled safely (a node
        never started counts as exited)."""
        p = self.popen
        if p is None or p.returncode is not None:
            return True
        try:
            return os.waitid(os.P_PID, p.pid,
                             os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
        except ChildProcessError:           # reaped elsewhere
            return True

    def _wait_exited(self, timeout_s: float) -> bool:
        """Wait (bounded) for the leader to exit, without reaping it; True if it did."""
        deadline = time.monotonic() + timeout_s
        while not self._exited():
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True

    def _reap(self) -> int | None:
        """Kill what is left of the group while the leader is a zombie (its pgid still
        reserved), then reap the leader; its exit code (None: never started)."""
        p = self.popen
        if p is None:
            return None
        if p.returncode is None:
            self._signal(signal.SIGKILL)
            p.wait()
        return p.returncode

    def wait_for_log(self, pattern: str, timeout_s: float) -> None:
        """Wait until ``pattern`` (regex, ``re.search``) appears in the log.

        Parameters
        ----------
        pattern : str
        timeout_s : float
            Bound on the wait [s].

        Raises
        ------
        NodeDied
            The node exited first.
        TimeoutError
            Not found within ``timeout_s``.
        """
        rx = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while True:
            if rx.search(self.log_text()):
                return
            if not self.alive():
                raise NodeDied(self.name, self.returncode, self.tail())
            if time.monotonic() > deadline:
                raise TimeoutError(f"node {self.name} not ready after {timeout_s:g} s:\n{self.tail()}")
            time.sleep(0.05)

    def _signal(self, sig: int) -> None:
        """``sig`` to the node's process group; never once the leader is reaped (its pgid
        may then belong to another process), nor before it started."""
        p = self.popen
        if p is None or p.returncode is not None:
            return
        try:
            os.killpg(p.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    def stop(self, timeout_s: float = 10.0) -> int | None:
        """SIGINT, wait, SIGTERM, wait, SIGKILL; the group's leftovers killed before the
        leader is reaped; returns the exit code (None: never started).

        Parameters
        ----------
        timeout_s : float
            Wait after SIGINT [s] (2 s after SIGTERM and SIGKILL).
        """
        if self.popen is None:
            return None
        for sig, wait in ((signal.SIGINT, timeout_s), (signal.SIGTERM, 2.0), (signal.SIGKILL, 2.0)):
            if self._exited():
                break
            self._signal(sig)
            self._wait_exited(wait)
        # The process group may hold children of the node: killed, then the leader reaped.
        return self._reap()


def stop_all(first, last=(), timeout_s: float = 8.0) -> None:
    """Stop ``first`` together (SIGINT to all, one shared bound), then ``last`` the same way.

    ``last`` is for the recorder: it must see the producers' final messages. The whole
    stop takes at most ``2 * (timeout_s + 4)`` s and usually well under a second.

    Parameters
    ----------
    first, last : iterable of NodeProcess or None
        None and never-started entries are skipped.
    timeout_s : float
        Each group's shared bound after SIGINT [s].
    """
    for group in (first, last):
        group = [n for n in group if n is not None and n.popen is not None]
        for n in group:
            if n.alive():
                n._signal(signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        for n in group:
            n._wait_exited(max(0.0, deadline - time.monotonic()))
        for n in group:
            n.stop(0.0 if not n.alive() else 0.5)
