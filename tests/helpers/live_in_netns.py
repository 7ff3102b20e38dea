"""Test helper: a real LiveServer (Foxglove WebSocket on PORT, dashboard on PORT + 1) fed
with acceleration messages, for the forwarder test (run inside a namespace).

    python live_in_netns.py PORT

Binds 127.0.0.1 (the loopback of the namespace it runs in), prints "ready", then offers one
/rsra/fuselage/accel message (real CDR, step k) every 2 ms until SIGTERM.
"""
import signal
import sys
import time

from rsra_common import interfaces as io
from rsra_tools.bag.typestore import repo_typestore
from rsra_tools.live.server import LiveServer

port = int(sys.argv[1])
store = repo_typestore()
T = store.types
srv = LiveServer("127.0.0.1", port, port + 1, duration_s=60.0, step_rate_hz=500.0).start()
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
print("ready", flush=True)
k = 0
while not stop:
    ns = k * 2_000_000
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    msg = T[io.TOPICS[io.ACCEL]](header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="body"),
                                 step=k, **{f: 0.001 * k for f in io.ACCEL_FIELDS})
    srv.offer(io.ACCEL, bytes(store.serialize_cdr(msg, io.TOPICS[io.ACCEL])))
    k += 1
    time.sleep(0.002)
srv.close()
