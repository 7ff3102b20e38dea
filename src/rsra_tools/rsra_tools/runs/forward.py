"""Forward TCP ports of this host into a network namespace, byte for byte (no rclpy).

``rsra run --live --hil netns`` serves the live view (Foxglove WebSocket on ``P``, dashboard
page on ``P + 1``) from the rig's network namespace, whose 127.0.0.1 is not the host's. This
module makes those ports reachable on the host at the addresses the run prints::

    host  --live-host:P   --(forwarder, this host's namespace)-->  127.0.0.1:P   rig namespace
    host  --live-host:P+1 --                                   -->  127.0.0.1:P+1 rig namespace

One process, listening in the host's namespace. Its connecting sockets are made by one
worker thread that has entered the rig's namespace (``setns(2)`` on ``/run/netns/NAME``;
a socket stays in the namespace it was created in, whichever thread uses it later). So no
address is added to the host's namespace, no route or veth reaches it, and nothing leaves
the machine: both legs are loopback connections, each in its own namespace. (A pair of
forwarders joined by a pathname Unix socket would work too; this needs one process, one
copy per byte and no socket file to clean up.)

Guarantees:

* **Byte-transparent** both ways (HTTP, the WebSocket upgrade and frames); many concurrent
  connections (up to ``max_connections``; more are closed at once and counted).
* **Half-close**: end of stream from one side is passed on as ``shutdown(SHUT_WR)`` to the
  other; the reverse direction goes on until it ends too.
* **Back-pressure, bounded memory**: each direction of a connection owns one ``chunk``-byte
  buffer and does not read again until the previous chunk has been written out; a peer
  that never reads stalls its sender through the kernel's socket buffers instead of
  growing this process. At most ``2 * chunk * max_connections`` bytes of user space.
* **Never slows the run**: niced (10), asyncio on epoll (no polling loop but a 0.5-s owner
  check), ``TCP_NODELAY`` on both legs.
* **Nothing left**: started by :func:`start` with the orchestrator's parent-death signal;
  it also exits when its owner pid changes, and on SIGTERM/SIGINT (closing every
  connection, then printing its counters).

Command line (what :func:`start` runs)::

    python -m rsra_tools.runs.forward --listen-host H --port P[:TP] ... [--target-host T]
        [--netns NAME|PATH] [--owner PID] [--nice N] [--max-connections N] [--chunk B]

It prints ``ready: ...`` once listening, ``stopped: {json counters}`` when it ends, and
exits 2 with ``port P on H is not free (...)`` when a port cannot be bound.
"""
from __future__ import annotations

import argparse
import asyncio
import ctypes
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import time
from concurrent.futures import BrokenExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any
from pathlib import Path

__all__ = ["Forwarder", "ForwardProcess", "PortBusy", "start", "netns_path", "CHUNK",
           "MAX_CONNECTIONS"]

CLONE_NEWNET = 0x40000000
#: Bytes each direction of a connection holds at most in user space.
CHUNK = 64 * 1024
MAX_CONNECTIONS = 64
CONNECT_TIMEOUT_S = 2.0
NETNS_DIR = "/run/netns"        # where `ip netns add` mounts a namespace


class PortBusy(OSError):
    """A listening port cannot be bound (the message names the port and host)."""


def netns_path(name: str) -> str:
    """The file of a named namespace (``ip netns add NAME``), or ``name`` if it is a path.

    Parameters
    ----------
    name : str
        A namespace name, or a path (any ``/`` in it).

    Returns
    -------
    str
        ``/run/netns/NAME`` or ``name`` unchanged.
    """
    return name if "/" in name else os.path.join(NETNS_DIR, name)


def enter_netns(path: str) -> None:
    """Move the *calling thread* into the network namespace at ``path`` (setns(2))."""
    libc = ctypes.CDLL(None, use_errno=True)
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    try:
        if libc.setns(fd, CLONE_NEWNET) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"setns({path}): {os.strerror(err)}")
    finally:
        os.close(fd)


def _thread_netns() -> int:
    return os.stat("/proc/thread-self/ns/net").st_ino


@dataclass
class Forwarder:
    """Listen on ``listen_host`` at each key of ``ports``; connect to ``target_host`` at its
    value, from inside the namespace ``netns`` (a path; None: this thread's namespace).

    Use :meth:`open` (binds; :class:`PortBusy`), then ``await serve(stop_event)``.
    """

    listen_host: str
    ports: dict[int, int]                    # listening port -> target port
    target_host: str = "127.0.0.1"
    netns: str | None = None
    max_connections: int = MAX_CONNECTIONS
    chunk: int = CHUNK
    counters: dict[str, int] = field(default_factory=lambda: dict(
        connections=0, active=0, peak_active=0, rejected=0, connect_failed=0,
        bytes_to_server=0, bytes_to_client=0))
    _listeners: list[tuple[socket.socket, int]] = field(default_factory=list)
    _pool: ThreadPoolExecutor | None = None
    _conns: set[asyncio.Task[None]] = field(default_factory=set)   # the open connections
    _last_fail_log: float = 0.0

    def open(self) -> "Forwarder":
        """Bind every listening port and enter the namespace (worker thread); checked."""
        for lport, tport in self.ports.items():
            self._listeners.append((self._listen(int(lport)), int(tport)))
        if self.netns:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="netns",
                                            initializer=enter_netns, initargs=(self.netns,))
        else:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="netns")
        if self.netns:      # the worker really is in that namespace (not assumed)
            try:
                got = self._pool.submit(_thread_netns).result(5.0)
            except BrokenExecutor:      # setns failed in the initializer (logged above)
                raise OSError(f"the worker thread could not enter {self.netns}") from None
            want = os.stat(self.netns).st_ino
            if got != want:
                raise OSError(f"worker thread in net:[{got}], not {self.netns} (net:[{want}])")
        return self

    def _listen(self, port: int) -> socket.socket:
        info = None
        for family in (socket.AF_INET, socket.AF_UNSPEC):   # IPv4 first, as the port check
            try:
                info = socket.getaddrinfo(self.listen_host, port, family, socket.SOCK_STREAM,
                                          flags=socket.AI_PASSIVE)[0]
                break
            except socket.gaierror as exc:
                err = exc
        if info is None:
            raise PortBusy(f"cannot resolve {self.listen_host}: {err}")
        s = socket.socket(info[0], socket.SOCK_STREAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(info[4])
        except OSError as exc:
            s.close()
            raise PortBusy(f"port {port} on {self.listen_host} is not free "
                           f"({exc.strerror or exc})") from None
        s.listen(128)
        s.setblocking(False)
        return s

    def describe(self) -> str:
        """One line naming each forward: ``host:port -> target:port [in netns]`` (after :meth:`open`)."""
        where = f" in {self.netns}" if self.netns else ""
        return ", ".join(f"{self.listen_host}:{s.getsockname()[1]} -> {self.target_host}:{t}{where}"
                         for s, t in self._listeners)

    async def serve(self, stop: asyncio.Event) -> dict:
        """Forward until ``stop`` is set; then close everything and return the counters."""
        accepts = [asyncio.create_task(self._accept(s, t)) for s, t in self._listeners]
        try:
            await stop.wait()
        finally:
            for t in accepts:
                t.cancel()
            for t in list(self._conns):
                t.cancel()
            await asyncio.gather(*accepts, *self._conns, return_exceptions=True)
            for s, _ in self._listeners:
                s.close()
            if self._pool is not None:
                self._pool.shutdown(wait=False)
        return dict(self.counters)

    async def _accept(self, lsock: socket.socket, tport: int) -> None:
        loop = asyncio.get_running_loop()
        while True:
            try:
                client, _ = await loop.sock_accept(lsock)
            except OSError as exc:      # e.g. out of file descriptors: keep listening
                print(f"forward: accept: {exc}", flush=True)
                await asyncio.sleep(0.1)
                continue
            if self.counters["active"] >= self.max_connections:
                client.close()
                self.counters["rejected"] += 1
                continue
            client.setblocking(False)
            task = asyncio.create_task(self._connection(client, tport))
            self._conns.add(task)
            task.add_done_callback(self._conns.discard)

    def _connect(self, port: int) -> socket.socket:
        """In the worker thread (so inside the namespace): a blocking connect to loopback."""
        s = socket.create_connection((self.target_host, port), timeout=CONNECT_TIMEOUT_S)
        s.setblocking(False)
        return s

    async def _connection(self, client: socket.socket, tport: int) -> None:
        c = self.counters
        c["connections"] += 1
        c["active"] += 1
        c["peak_active"] = max(c["peak_active"], c["active"])
        loop = asyncio.get_running_loop()
        upstream = None
        try:
            try:
                upstream = await loop.run_in_executor(self._pool, self._connect, tport)
            except OSError as exc:      # the server is not up (yet): the client sees a close
                c["connect_failed"] += 1
                if time.monotonic() - self._last_fail_log > 5.0:
                    self._last_fail_log = time.monotonic()
                    print(f"forward: {self.target_host}:{tport}: {exc}", flush=True)
                return
            for s in (client, upstream):
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            pipes = [asyncio.create_task(self._pipe(client, upstream, "bytes_to_server")),
                     asyncio.create_task(self._pipe(upstream, client, "bytes_to_client"))]
            try:                # both ends (half-close), or the first error
                await asyncio.wait(pipes, return_when=asyncio.FIRST_EXCEPTION)
            finally:            # a reset (or our own cancellation) ends both directions
                for t in pipes:
                    t.cancel()
                await asyncio.gather(*pipes, return_exceptions=True)
        finally:
            c["active"] -= 1
            client.close()
            if upstream is not None:
                upstream.close()

    async def _pipe(self, src: socket.socket, dst: socket.socket, key: str) -> None:
        """``src`` -> ``dst`` through one buffer: read again only once the last chunk is out."""
        loop = asyncio.get_running_loop()
        buf = bytearray(self.chunk)
        view = memoryview(buf)
        while True:
            n = await loop.sock_recv_into(src, buf)
            if n == 0:
                break
            await loop.sock_sendall(dst, view[:n])
            self.counters[key] += n
        try:                    # half-close: pass the end of stream on, keep the other way
            dst.shutdown(socket.SHUT_WR)
        except OSError:
            pass


# -- the process --------------------------------------------------------------------------
def _parse_ports(specs) -> dict:
    ports = {}
    for spec in specs:
        lp, _, tp = str(spec).partition(":")
        ports[int(lp)] = int(tp or lp)
    return ports


async def _main_async(fwd: Forwarder, owner: int | None) -> dict:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        loop.add_signal_handler(sig, stop.set)

    async def watch_owner():
        while owner is not None and not stop.is_set():
            if os.getppid() != owner:
                stop.set()
            await asyncio.sleep(0.5)
    watcher = asyncio.create_task(watch_owner())
    print(f"ready: {fwd.describe()}", flush=True)
    try:
        return await fwd.serve(stop)
    finally:
        watcher.cancel()


def _peak_rss_kb() -> int | None:
    """This process's peak resident memory [kB] (VmHWM: since its exec; ru_maxrss would
    carry the forking parent's)."""
    try:
        with open("/proc/self/status") as f:
            return next(int(ln.split()[1]) for ln in f if ln.startswith("VmHWM:"))
    except (OSError, StopIteration, ValueError):
        return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.runs.forward")
    ap.add_argument("--listen-host", default="127.0.0.1")
    ap.add_argument("--port", action="append", required=True, metavar="P[:TP]")
    ap.add_argument("--target-host", default="127.0.0.1")
    ap.add_argument("--netns", help="namespace name (ip netns) or path to connect from")
    ap.add_argument("--owner", type=int, help="exit when the parent is no longer this pid")
    ap.add_argument("--nice", type=int, default=10)
    ap.add_argument("--max-connections", type=int, default=MAX_CONNECTIONS)
    ap.add_argument("--chunk", type=int, default=CHUNK)
    a = ap.parse_args(argv)
    if a.nice:
        os.nice(a.nice)
    fwd = Forwarder(a.listen_host, _parse_ports(a.port), a.target_host,
                    netns_path(a.netns) if a.netns else None, a.max_connections, a.chunk)
    try:
        fwd.open()
    except PortBusy as exc:
        print(f"forward: {exc}", flush=True)
        return 2
    except OSError as exc:
        print(f"forward: cannot enter the namespace: {exc}", flush=True)
        return 1
    counters = asyncio.run(_main_async(fwd, a.owner))
    ru = resource.getrusage(resource.RUSAGE_SELF)
    counters["cpu_s"] = round(ru.ru_utime + ru.ru_stime, 3)     # its whole life, start-up too
    counters["peak_rss_kb"] = _peak_rss_kb()
    print("stopped: " + json.dumps(counters), flush=True)
    return 0


# -- the orchestrator's side ----------------------------------------------------------------
@dataclass
class ForwardProcess:
    """A started forwarder process; :meth:`stop` ends it and returns its counters."""

    popen: subprocess.Popen
    log: Path
    listen_host: str
    ports: dict[int, int]
    netns: str | None
    counters: dict[str, Any] | None = None

    def stop(self, timeout_s: float = 3.0) -> dict | None:
        """End the forwarder (SIGTERM, SIGKILL after ``timeout_s``) and read its counters.

        Parameters
        ----------
        timeout_s : float
            Wait for its exit after SIGTERM [s].

        Returns
        -------
        dict or None
            The counters of its ``stopped: {json}`` log line, None if it printed none.
        """
        if self.popen.poll() is None:
            self.popen.terminate()
            try:
                self.popen.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.popen.kill()
                self.popen.wait(5.0)
        for line in reversed(_read(self.log).splitlines()):
            if line.startswith("stopped: "):
                self.counters = json.loads(line[len("stopped: "):])
                break
        return self.counters

    def describe(self) -> dict:
        """The forwarding for run.json ``hil.live_forward``: host, ports, pid, log, exit code, counters."""
        return {"listen_host": self.listen_host, "netns": self.netns,
                "ports": [{"host_port": lp, "target": f"127.0.0.1:{tp}"}
                          for lp, tp in self.ports.items()],
                "how": "one host-side process; its connecting sockets are made in the "
                       "target namespace (setns), so both legs are loopback connections",
                "pid": self.popen.pid, "log": str(self.log),
                # 0 when stopped at the end; anything else: it ended early (see its log)
                "exit_code": self.popen.poll(), "counters": self.counters}


def _read(path: Path) -> str:
    try:
        return Path(path).read_text(errors="replace")
    except OSError:
        return ""


def start(listen_host: str, ports: dict, log: Path, netns: str | None = None,
          timeout_s: float = 10.0, max_connections: int = MAX_CONNECTIONS) -> ForwardProcess:
    """Start the forwarder process (dies with this process) and wait until it listens.

    Parameters
    ----------
    listen_host : str
        Host address to listen on.
    ports : dict of int to int
        Host port -> port in the namespace (at 127.0.0.1).
    log : Path
        The process's output file (parent directories created; overwritten).
    netns : str, optional
        Namespace name or path to connect from; None: this namespace.
    timeout_s : float
        Wait for ``ready:`` in the log [s].
    max_connections : int
        Concurrent connections accepted; more are closed at once and counted.

    Returns
    -------
    ForwardProcess
        Listening.

    Raises
    ------
    PortBusy
        A port was taken meanwhile (the process exited 2; its message).
    RuntimeError
        It exited otherwise, or was not ready within ``timeout_s`` (stopped; its output is
        the message).
    """
    from rsra_tools.runs.orchestrate import spawn
    cmd = [sys.executable, "-m", "rsra_tools.runs.forward", "--listen-host", listen_host,
           "--owner", str(os.getpid()), "--max-connections", str(int(max_connections))]
    for lp, tp in ports.items():
        cmd += ["--port", f"{int(lp)}:{int(tp)}"]
    if netns:
        cmd += ["--netns", netns]
    Path(log).parent.mkdir(parents=True, exist_ok=True)
    with open(log, "wb") as f:
        popen = spawn(cmd, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    proc = ForwardProcess(popen, Path(log), listen_host, dict(ports), netns)
    deadline = time.monotonic() + timeout_s
    while "ready: " not in _read(log):
        code = popen.poll()
        if code is not None or time.monotonic() > deadline:
            proc.stop(0.5)
            text = _read(log).strip().removeprefix("forward: ")
            if code == 2:
                raise PortBusy(text)
            raise RuntimeError(f"the live-view forwarder did not start: {text or code}")
        time.sleep(0.02)
    return proc


if __name__ == "__main__":
    sys.exit(main())
