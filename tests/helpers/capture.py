"""Capture the simulator's sensor streams and its last status, write them as JSON, exit 0.

usage: capture.py <out.json>

Subscribes FuselageAccel, RotorState and SimulatorStatus; logs "capture ready" once its
subscriptions exist; keeps the first message of every step (the simulator may repeat step 0
during startup); exits after a final status (message starting "finished"/"interrupted" or
diverged) or on SIGINT/SIGTERM, writing
{"accel": [[step, u_dot..r_dot]], "rotor": [[step, azimuth, omega, *blade_flap,
*blade_flap_rate, *mbc, *mbc_rate]], "status": {...last status...}}.
"""
import json
import os
import signal
import sys

import rclpy
from rclpy.signals import SignalHandlerOptions

from msgjson import to_dict


def main():
    out = sys.argv[1]
    from rsra_common import interfaces as I
    from rsra_msgs.msg import FuselageAccel, RotorState, SimulatorStatus
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('rsra_test_capture')
    accel, rotor, status = {}, {}, []

    def on_accel(m):
        accel.setdefault(m.step, [m.step, m.u_dot, m.v_dot, m.w_dot, m.p_dot, m.q_dot, m.r_dot])

    def on_rotor(m):
        rotor.setdefault(m.step, [m.step, m.azimuth, m.omega, *m.blade_flap, *m.blade_flap_rate,
                                  *m.mbc, *m.mbc_rate])

    def on_status(m):
        status.append(to_dict(m))
        if m.diverged or m.message.startswith(('finished', 'interrupted')):
            stop.append(1)

    from rsra_common.fastspin import SubscriptionSpinner
    subs = [node.create_subscription(FuselageAccel, I.ACCEL, on_accel, I.qos('record')),
            node.create_subscription(RotorState, I.ROTOR_STATE, on_rotor, I.qos('record')),
            node.create_subscription(SimulatorStatus, I.SIM_STATUS, on_status, I.qos('record'))]
    spin = SubscriptionSpinner(node, subs)
    node.get_logger().info('capture ready')
    while not stop:
        spin.spin_once(0.1)
    while spin.spin_once(0.05):     # drain what is already queued
        pass
    data = {'accel': [accel[k] for k in sorted(accel)], 'rotor': [rotor[k] for k in sorted(rotor)],
            'status': status[-1] if status else None}
    with open(out + '.tmp', 'w') as f:
        json.dump(data, f)
    os.replace(out + '.tmp', out)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
