"""Feed a controller node a run of steps, paced or as a backlog; note its commands.

    backlogpub.py FRAMES.json OUT.json paced
    backlogpub.py FRAMES.json OUT.json burst PID

FRAMES.json: a list of {"step": k, "accel": hex, "rotor": hex} (serialized FuselageAccel and
RotorState bytes). ``paced``: each step's accel then rotor bytes are published and its
command awaited before the next. ``burst``: the node's process PID is stopped (SIGSTOP), every
step is published, then it is resumed (SIGCONT): what a node finds after a stall, a backlog
on each topic. OUT.json: {"commands": {step: [b1s, theta_c, a1s]}}.
"""
import json
import os
import signal
import sys
import time

import rclpy
from rclpy.signals import SignalHandlerOptions


def main():
    frames = json.load(open(sys.argv[1]))
    mode = sys.argv[3]
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rsra_common import interfaces as io
    from rsra_msgs.msg import FuselageAccel, RotorState, SwashplateCommand
    node = Node("rsra_backlogpub")
    pa = node.create_publisher(FuselageAccel, io.ACCEL, io.qos("data"))
    pr = node.create_publisher(RotorState, io.ROTOR_STATE, io.qos("data"))
    got: dict = {}
    sub = node.create_subscription(
        SwashplateCommand, io.CMD_VIBRATION,
        lambda m: got.setdefault(int(m.step), [m.b1s, m.theta_c, m.a1s]), io.qos("data"))
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    deadline = time.monotonic() + 30
    while pa.get_subscription_count() < 1 or pr.get_subscription_count() < 1 \
            or sub.get_publisher_count() < 1:
        ex.spin_once(timeout_sec=0.05)
        if time.monotonic() > deadline:
            print("controller not discovered", file=sys.stderr)
            return 1
    time.sleep(0.3)             # both sides matched (discovery is not symmetric)
    steps = [f["step"] for f in frames]

    def wait_for(k, timeout):
        t_end = time.monotonic() + timeout
        while k not in got and time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.01)
        return k in got

    if mode == "paced":
        for f in frames:
            pa.publish(bytes.fromhex(f["accel"]))
            pr.publish(bytes.fromhex(f["rotor"]))
            if not wait_for(f["step"], 5.0):
                print(f"no answer to step {f['step']}", file=sys.stderr)
                return 1
    else:
        pid = int(sys.argv[4])
        os.kill(pid, signal.SIGSTOP)
        try:
            for f in frames:
                pa.publish(bytes.fromhex(f["accel"]))
                pr.publish(bytes.fromhex(f["rotor"]))
            t_end = time.monotonic() + 0.2
            while time.monotonic() < t_end:   # the writers push the samples to the reader
                ex.spin_once(timeout_sec=0.01)
        finally:
            os.kill(pid, signal.SIGCONT)
        if not wait_for(steps[-1], 10.0):
            print(f"no answer to step {steps[-1]}", file=sys.stderr)
            return 1
        t_end = time.monotonic() + 0.3
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.01)
    json.dump({"commands": got}, open(sys.argv[2], "w"))
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
