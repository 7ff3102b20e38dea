"""The live-view port forwarder (``rsra_tools.runs.forward``) on its own, without namespaces.

The real forwarder process (``python -m rsra_tools.runs.forward``, started as the run starts
it) between real TCP sockets on this host's loopback:

* bytes both ways, unchanged (4 MB each way at once, read while writing);
* half-close: a client that shuts down its sending side still gets everything the server
  sends after seeing the end of stream;
* concurrent connections (16 held open together, each with its own bytes); beyond the
  bound, closed and counted;
* back-pressure: a server flooding a client that never reads is stalled; the forwarder's
  memory does not grow with what was offered;
* a port already taken: PortBusy naming it; a target that is not listening: the client's
  connection is closed and counted.
The namespace leg (setns into the rig) is tested with a real run in tests/test_hilnet.py.
"""
import hashlib
import os
import socket
import threading
import time
from pathlib import Path

import pytest

from rsra_tools.runs import forward


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class EchoServer(threading.Thread):
    """Echoes every byte as it arrives; after the client's end of stream sends ``BYE`` + the
    byte count and closes (an answer that only a kept-open reverse direction delivers)."""

    def __init__(self):
        super().__init__(daemon=True)
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]

    def run(self):
        while True:
            try:
                c, _ = self.sock.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(c,), daemon=True).start()

    @staticmethod
    def _serve(c):
        n = 0
        with c:
            while data := c.recv(65536):
                c.sendall(data)
                n += len(data)
            c.sendall(b"BYE %d" % n)

    def close(self):
        self.sock.close()


@pytest.fixture
def echo_fwd(tmp_path):
    echo = EchoServer()
    echo.start()
    port = _free_port()
    fp = forward.start("127.0.0.1", {port: echo.port}, tmp_path / "forward.log")
    yield port, fp, echo.port
    fp.stop()
    echo.close()


def _exchange(port, payload: bytes, hold=None) -> bytes:
    """Send ``payload`` (while reading), half-close, read to the end."""
    s = socket.create_connection(("127.0.0.1", port), timeout=20)
    got = []

    def send():
        if hold is not None:
            hold.wait(20)
        s.sendall(payload)
        s.shutdown(socket.SHUT_WR)
    t = threading.Thread(target=send)
    t.start()
    while data := s.recv(65536):
        got.append(data)
    t.join()
    s.close()
    return b"".join(got)


def test_bytes_both_ways_and_half_close(echo_fwd):
    port, fp, _ = echo_fwd
    payload = os.urandom(4 * 2**20)
    back = _exchange(port, payload)
    # everything echoed, in order, and the answer sent after the client's end of stream
    assert back[:len(payload)] == payload
    assert back[len(payload):] == b"BYE %d" % len(payload)
    c = fp.stop()
    assert c["bytes_to_server"] == len(payload)
    assert c["bytes_to_client"] == len(payload) + len(b"BYE %d" % len(payload))


def test_concurrent_connections_each_get_their_own_bytes(echo_fwd):
    port, fp, echo_port = echo_fwd
    n = 16
    payloads = [os.urandom(256 * 1024 + i) for i in range(n)]
    results = [None] * n
    hold = threading.Event()        # every connection open before any sends

    def one(i):
        results[i] = _exchange(port, payloads[i], hold)
    threads = [threading.Thread(target=one, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    deadline = time.monotonic() + 10
    while _established(echo_port) < n and time.monotonic() < deadline:   # forwarder's legs
        time.sleep(0.01)
    hold.set()
    for t in threads:
        t.join(30)
    for p, r in zip(payloads, results):
        assert hashlib.sha256(r).digest() == hashlib.sha256(p + b"BYE %d" % len(p)).digest()
    c = fp.stop()
    assert c["connections"] == n and c["peak_active"] == n and c["active"] == 0, c


def test_connections_beyond_the_bound_are_closed_and_counted(tmp_path):
    """The bound on concurrent connections (and so on the forwarder's buffers): the third
    of two allowed is closed at once; the two held open still work."""
    echo = EchoServer()
    echo.start()
    port = _free_port()
    fp = forward.start("127.0.0.1", {port: echo.port}, tmp_path / "f.log", max_connections=2)
    try:
        held = [socket.create_connection(("127.0.0.1", port), timeout=10) for _ in range(2)]
        deadline = time.monotonic() + 10
        while _established(echo.port) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
        extra = socket.create_connection(("127.0.0.1", port), timeout=10)
        assert extra.recv(10) == b""
        extra.close()
        for s in held:
            s.sendall(b"ping")
            assert s.recv(10) == b"ping"
            s.close()
    finally:
        c = fp.stop()
        echo.close()
    assert c["rejected"] == 1 and c["connections"] == 2 and c["peak_active"] == 2, c


def _established(port) -> int:
    """Connections to ``port`` in state ESTABLISHED, counted on the connecting side
    (/proc/net/tcp: remote address ends in the port)."""
    hexport = f":{port:04X}"
    n = 0
    for line in Path("/proc/net/tcp").read_text().splitlines()[1:]:
        f = line.split()
        if f[2].endswith(hexport) and f[3] == "01":
            n += 1
    return n


def _rss_mb(pid) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS")


def test_a_client_that_never_reads_stalls_the_sender_not_the_forwarder_memory(tmp_path):
    """A server offers 256 MB to a client that never reads: the forwarder stops reading
    (back-pressure), the server's sends block, and the forwarder's RSS stays flat."""
    total = 256 * 2**20
    flood = socket.create_server(("127.0.0.1", 0))
    sent = [0]

    def serve():
        c, _ = flood.accept()
        c.settimeout(1.0)
        block = b"\0" * 65536
        try:
            while sent[0] < total:
                sent[0] += c.send(block)
        except OSError:         # timed out (stalled) or closed at the end of the test
            pass
        finally:
            c.close()
    t = threading.Thread(target=serve, daemon=True)
    t.start()
    port = _free_port()
    fp = forward.start("127.0.0.1", {port: flood.getsockname()[1]}, tmp_path / "f.log")
    try:
        rss0 = _rss_mb(fp.popen.pid)
        client = socket.socket()
        client.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        client.connect(("127.0.0.1", port))
        t.join(15)              # the sender gives up once a send blocks for 1 s
        rss1 = _rss_mb(fp.popen.pid)
        client.close()
    finally:
        c = fp.stop()
        flood.close()
    print(f"never-reading client: {sent[0] / 2**20:.1f} MB of {total / 2**20:.0f} MB left the "
          f"sender (kernel socket buffers); forwarder RSS {rss0:.1f} -> {rss1:.1f} MB, "
          f"{c['bytes_to_client'] / 2**20:.1f} MB passed on")
    assert sent[0] < total / 2, "the sender was never stalled"
    assert rss1 - rss0 < 8.0, (rss0, rss1)


def test_port_taken_is_refused_by_name_and_a_dead_target_closes_the_client(tmp_path):
    taken = socket.create_server(("127.0.0.1", 0))
    p = taken.getsockname()[1]
    try:
        with pytest.raises(forward.PortBusy, match=f"port {p} on 127.0.0.1"):
            forward.start("127.0.0.1", {p: p}, tmp_path / "busy.log")
    finally:
        taken.close()
    port, dead = _free_port(), _free_port()
    fp = forward.start("127.0.0.1", {port: dead}, tmp_path / "dead.log")
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=10)
        assert s.recv(10) == b""        # closed: nothing to reach behind it
        s.close()
    finally:
        c = fp.stop()
    assert c["connect_failed"] == 1 and c["active"] == 0


def test_the_run_port_check_refuses_a_listener_not_a_closed_connection():
    """`rsra run --live` checks its ports before anything starts: a port that still has a
    closed connection in TIME_WAIT (the server closed first, as the forwarder, the
    dashboard's HTTP server and a WebSocket server do) is free for the next run; a
    listening socket is not."""
    from rsra_tools.live.server import PortInUse, check_ports
    srv = socket.create_server(("127.0.0.1", 0))
    port = srv.getsockname()[1]
    cli = socket.create_connection(("127.0.0.1", port))
    conn, _ = srv.accept()
    with pytest.raises(PortInUse, match=f"port {port} on 127.0.0.1"):
        check_ports("127.0.0.1", {"ws": port})
    conn.close()                # server side first: its end goes to TIME_WAIT
    assert cli.recv(1) == b""
    cli.close()
    srv.close()
    states = [ln.split()[3] for ln in Path("/proc/net/tcp").read_text().splitlines()[1:]
              if ln.split()[1].endswith(f":{port:04X}")]
    assert "06" in states, states       # TIME_WAIT on the port
    check_ports("127.0.0.1", {"ws": port})
