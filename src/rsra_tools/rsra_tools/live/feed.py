"""The live view in a process of its own, fed through a pipe by a node that already has the messages.

The recorder (``rsra run --live``, ``live:=true``) receives every run topic for the bag. A
separate viewer node would subscribe to them again, and every extra matched DDS reader
costs each publisher a delivery per message on the lockstep loop's critical path (measured:
the run's CPU +43 %, its real-time factor 0.72 of without). A server thread inside the
recorder would share its interpreter lock, so a starved viewer could hold up the bag. So the
recorder hands each raw message to a pipe (:class:`FeedWriter`: one non-blocking
``os.write`` of at most ``PIPE_BUF`` bytes, atomic; a full pipe drops the message and counts
it) and the server runs in a child process at ``SCHED_IDLE`` (it gets a CPU only when no
run process wants one: a starved server loses frames, counted, and never the run; the
recorder does not wait for it) (:func:`serve`, ``python -m rsra_tools.live.feed``) that reads the pipe and feeds :class:`.server.LiveServer`.

Frame: ``<u16 topic index><u32 length><CDR bytes>``; index :data:`LINK` carries the HIL link
state as JSON. The child ends on end of file (the recorder closed the pipe or died), then
logs its counters (``live: stopped: ...``) and exits 0; before serving it prints ``ready``
or ``error: <reason>`` on its status pipe, so a port in use is reported by the recorder
before it creates the bag.
"""
from __future__ import annotations

import argparse
import errno
import fcntl
import json
import os
import select
import struct
import subprocess
import sys

from .server import STREAMED

__all__ = ["FeedWriter", "spawn", "serve", "wake", "TOPICS", "LINK"]

#: Topic of each index (the order of :data:`.server.STREAMED`).
TOPICS = tuple(STREAMED)
#: The index of a link-state frame (JSON text).
LINK = 0xFFFF
_HEAD = struct.Struct("<HI")
_INDEX = {t: i for i, t in enumerate(TOPICS)}
#: Pipe capacity asked for (Linux caps it at /proc/sys/fs/pipe-max-size, 1 MiB by default):
#: about 1.4 s of a 500-Hz run's messages.
PIPE_BYTES = 1 << 20
_F_SETPIPE_SZ = getattr(fcntl, "F_SETPIPE_SZ", 1031)


class FeedWriter:
    """The writing end (in the recorder): never blocks, drops and counts when full."""

    def __init__(self, fd: int):
        self.fd = fd
        os.set_blocking(fd, False)
        self.sent = self.dropped = 0

    def offer(self, topic: str, raw) -> None:
        """Send one raw message of a streamed topic; never blocks (other topics: ignored).

        A frame longer than ``PIPE_BUF``, a full pipe or a closed reader drops it and counts it
        in ``dropped``.

        Parameters
        ----------
        topic : str
            The topic (one of :data:`TOPICS`, else nothing is sent).
        raw : bytes
            Its CDR bytes.

        Raises
        ------
        OSError
            A write error other than a full pipe or ``EPIPE``.
        """
        i = _INDEX.get(topic)
        if i is None:
            return
        self._write(i, raw)

    def link(self, state_json: str) -> None:
        """Send the HIL link state as a :data:`LINK` frame; never blocks (drops as :meth:`offer`).

        Parameters
        ----------
        state_json : str
            The state as JSON text.

        Raises
        ------
        OSError
            A write error other than a full pipe or ``EPIPE``.
        """
        self._write(LINK, state_json.encode())

    def _write(self, i: int, raw) -> None:
        frame = _HEAD.pack(i, len(raw)) + raw
        if len(frame) > select.PIPE_BUF:      # not atomic: never split a frame
            self.dropped += 1
            return
        try:
            os.write(self.fd, frame)
            self.sent += 1
        except BlockingIOError:
            self.dropped += 1
        except OSError as exc:                # the child is gone: stop feeding it
            if exc.errno != errno.EPIPE:
                raise
            self.dropped += 1

    def close(self) -> None:
        """Close the pipe's writing end (the child then ends); again: nothing."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


def spawn(cfg: dict, timeout_s: float = 20.0):
    """Start the live server process for ``cfg`` and return once it serves.

    The child (:func:`serve`) dies with its parent, runs at niceness ``nice`` and, with
    ``idle``, at ``SCHED_IDLE``; the data pipe is asked for :data:`PIPE_BYTES`.

    Parameters
    ----------
    cfg : dict
        ``host``, ``port``, ``http_port`` (None or absent: no page), optional
        ``duration_s``, ``step_rate_hz``, ``limits``, ``nice`` (default 10), ``idle``
        (``SCHED_IDLE``, default true). Passed to the child as JSON.
    timeout_s : float
        Wait for the child's ``ready`` [s].

    Returns
    -------
    (subprocess.Popen, FeedWriter)
        The child and the writing end of its data pipe.

    Raises
    ------
    rsra_tools.live.server.PortInUse
        A port is out of range or taken (checked here, before the child starts).
    RuntimeError
        The child reported an error, or said nothing within ``timeout_s`` (it is killed).
    """
    from rsra_tools.runs.orchestrate import die_with_parent
    from .server import check_ports
    http = cfg.get("http_port")
    check_ports(cfg["host"], {"live": int(cfg["port"]), **({"dashboard": http} if http else {})})
    r_data, w_data = os.pipe()
    r_stat, w_stat = os.pipe()
    try:
        fcntl.fcntl(w_data, _F_SETPIPE_SZ, PIPE_BYTES)
    except OSError:
        pass                                   # the default 64 KiB: fewer frames buffered
    cmd = [sys.executable, "-m", __name__, "--data-fd", str(r_data), "--status-fd", str(w_stat),
           "--config", json.dumps(cfg)]
    nice = int(cfg.get("nice", 10))
    idle = bool(cfg.get("idle", True))

    def child_setup():
        die_with_parent()
        os.nice(nice)
        if idle:        # runs only on a CPU nothing else wants; its threads inherit it
            try:
                os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
            except (OSError, AttributeError):
                pass
    proc = subprocess.Popen(cmd, pass_fds=(r_data, w_stat), preexec_fn=child_setup,
                            stdin=subprocess.DEVNULL)
    os.close(r_data)
    os.close(w_stat)
    status = b""
    try:
        while b"\n" not in status:
            ready, _, _ = select.select([r_stat], [], [], timeout_s)
            chunk = os.read(r_stat, 4096) if ready else b""
            if not chunk:
                break
            status += chunk
    finally:
        os.close(r_stat)
    line = status.decode(errors="replace").strip()
    if line != "ready":
        proc.kill()
        proc.wait()
        os.close(w_data)
        reason = line.removeprefix("error: ") or f"no answer within {timeout_s:g} s"
        raise RuntimeError(f"live view server: {reason}")
    return proc, FeedWriter(w_data)


def wake(pid: int) -> bool:
    """Every thread of the server process back to SCHED_OTHER (its niceness kept).

    So that it drains and stops promptly once its pipe closes: at SCHED_IDLE on a busy
    machine it would wait for a free CPU, and the recorder waits for it.

    Parameters
    ----------
    pid : int
        The server process.

    Returns
    -------
    bool
        False if the process's threads cannot be listed or any one not rescheduled.
    """
    ok = True
    try:
        tids = [int(t) for t in os.listdir(f"/proc/{pid}/task")]
    except OSError:
        return False
    for tid in tids:
        try:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except (OSError, AttributeError):
            ok = False
    return ok


def _cpu_s() -> float:
    import resource
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _frames(buf: bytearray):
    """Complete frames at the front of ``buf`` (consumed): ``[(index, bytes)]``."""
    out = []
    pos = 0
    n = len(buf)
    while n - pos >= _HEAD.size:
        i, size = _HEAD.unpack_from(buf, pos)
        end = pos + _HEAD.size + size
        if end > n:
            break
        out.append((i, bytes(buf[pos + _HEAD.size:end])))
        pos = end
    del buf[:pos]
    return out


def serve(data_fd: int, status_fd: int, cfg: dict) -> int:
    """The child: start the server, say ``ready``, feed it from the pipe until end of file.

    Derived-channel inputs are always offered, display-only topics only while a client
    wants them; link frames go to ``link_text``. On exit it closes the server and logs its
    counters and CPU time to stderr.

    Parameters
    ----------
    data_fd : int
        Reading end of the data pipe (frames of :class:`FeedWriter`).
    status_fd : int
        Writing end of the status pipe (``ready`` or ``error: <reason>``).
    cfg : dict
        As :func:`spawn`'s (``host``, ``port``, ``http_port``, ``duration_s``,
        ``step_rate_hz``, ``limits``).

    Returns
    -------
    int
        0 after end of file; 2 when the server did not start (the error was written to
        ``status_fd``, nothing raised).
    """
    import logging
    from .server import DERIVED_INPUTS, LiveServer
    logging.basicConfig(level=logging.INFO, format="[live] %(message)s", stream=sys.stderr)
    host, port, http = cfg["host"], int(cfg["port"]), cfg.get("http_port")
    try:                    # the ports were checked by spawn(), in the recorder
        server = LiveServer(host, port, http, duration_s=float(cfg.get("duration_s", 0.0)),
                            step_rate_hz=float(cfg.get("step_rate_hz", 500.0)),
                            limits=cfg.get("limits")).start()
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which exits 2
        os.write(status_fd, f"error: {type(exc).__name__}: {exc}\n".encode())
        return 2
    os.write(status_fd, b"ready\n")
    os.close(status_fd)
    cpu_ready = _cpu_s()
    buf = bytearray()
    try:
        while True:
            chunk = os.read(data_fd, 1 << 16)
            if not chunk:
                break
            buf += chunk
            for i, raw in _frames(buf):
                if i == LINK:
                    server.link_text(raw)
                elif i < len(TOPICS):
                    t = TOPICS[i]     # a display-only topic only while a client wants it
                    if t in DERIVED_INPUTS or server.wanted(t):
                        server.offer(t, raw)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
        print(f"live: stopped: {server.counters_text()}; server CPU {cpu_ready:.2f} s to "
              f"start, {_cpu_s() - cpu_ready:.2f} s serving", file=sys.stderr, flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rsra_tools.live.feed",
                                 description="the live view's server process (started by the "
                                             "recorder; reads its pipe)")
    ap.add_argument("--data-fd", type=int, required=True)
    ap.add_argument("--status-fd", type=int, required=True)
    ap.add_argument("--config", required=True, help="JSON: host, port, http_port, ...")
    a = ap.parse_args(argv)
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # ends with the pipe, after the bag
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return serve(a.data_fd, a.status_fd, json.loads(a.config))


if __name__ == "__main__":
    sys.exit(main())
