"""The live view's pipe feed (rsra_tools.live.feed): framing, never blocking, the server process."""
import os
import select
import struct
import socket

import pytest

from rsra_tools.live import feed


def _read_all(fd):
    out = bytearray()
    while True:
        r, _, _ = select.select([fd], [], [], 0.2)
        if not r:
            return bytes(out)
        chunk = os.read(fd, 1 << 16)
        if not chunk:
            return bytes(out)
        out += chunk


def test_frames_cross_the_pipe_intact_and_in_order_across_partial_reads():
    r, w = os.pipe()
    fw = feed.FeedWriter(w)
    msgs = [(feed.TOPICS[i % len(feed.TOPICS)], bytes([i % 251]) * (1 + 37 * i % 900))
            for i in range(60)]
    for t, raw in msgs:
        fw.offer(t, raw)
    fw.offer("/not/a/run/topic", b"x")          # not streamed: ignored, not counted
    fw.link('{"state": "down"}')
    fw.close()
    data = _read_all(r)
    os.close(r)
    # read back with an independent parser, a few bytes at a time (partial frames)
    got, buf = [], bytearray()
    for k in range(0, len(data), 7):
        buf += data[k:k + 7]
        got += feed._frames(buf)
    assert not buf
    assert [(feed.TOPICS[i] if i != feed.LINK else "link", raw) for i, raw in got] == \
        msgs + [("link", b'{"state": "down"}')]
    head = struct.unpack_from("<HI", data)        # the documented frame head
    assert head == (feed.TOPICS.index(msgs[0][0]), len(msgs[0][1]))
    assert fw.sent == 61 and fw.dropped == 0


def test_a_full_pipe_drops_and_counts_and_never_blocks():
    r, w = os.pipe()
    fw = feed.FeedWriter(w)                       # nobody reads: the pipe fills
    n = 0
    while fw.dropped < 10:
        fw.offer(feed.TOPICS[0], b"\0" * 1000)
        n += 1
        assert n < 100_000                        # it would block (or grow) here if it could
    assert fw.sent + fw.dropped == n and fw.sent > 0
    # a frame over PIPE_BUF could be split by a concurrent reader: never written
    before = fw.sent
    fw.offer(feed.TOPICS[0], b"\0" * select.PIPE_BUF)
    assert fw.sent == before
    data = _read_all(r)
    assert len(feed._frames(bytearray(data))) == fw.sent   # whole frames only
    fw.close()
    os.close(r)


def test_server_process_refuses_a_taken_port_by_name_and_ends_on_end_of_file():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        cfg = {"host": "127.0.0.1", "port": port, "http_port": None, "duration_s": 1.0,
               "step_rate_hz": 500.0, "limits": None, "nice": 0}
        with pytest.raises(ValueError, match=str(port)):
            feed.spawn(cfg)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    proc, fw = feed.spawn({**cfg, "port": free, "idle": True})
    try:
        with socket.create_connection(("127.0.0.1", free), timeout=5):
            pass                                   # serving
        # it runs only on a CPU nothing else wants, every thread of it
        tids = [int(t) for t in os.listdir(f"/proc/{proc.pid}/task")]
        assert len(tids) > 2 and all(os.sched_getscheduler(t) == os.SCHED_IDLE for t in tids)
        fw.close()                                 # end of file: the server stops by itself
        assert proc.wait(timeout=20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_wake_takes_every_thread_of_an_idle_process_back_to_sched_other():
    import subprocess
    import sys
    code = ("import os, threading, time\n"
            "os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))\n"
            "[threading.Thread(target=time.sleep, args=(30,), daemon=True).start() for _ in range(3)]\n"
            "print('up', flush=True); time.sleep(30)\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "up"
        tids = [int(t) for t in os.listdir(f"/proc/{p.pid}/task")]
        assert len(tids) == 4
        assert all(os.sched_getscheduler(t) == os.SCHED_IDLE for t in tids)   # inherited
        assert feed.wake(p.pid)
        assert all(os.sched_getscheduler(t) == os.SCHED_OTHER for t in tids)
    finally:
        p.kill()
        p.wait()
