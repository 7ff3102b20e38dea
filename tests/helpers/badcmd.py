"""The simulator's vibration-controller source, with invalid commands on steps first..last.

usage: badcmd.py <first> <last>

It answers every RotorState step k with a valid zero command on /rsra/swashplate/vibration.
For each step k in [first, last] it first sends, on the same topic (so the simulator, which
waits for the valid one, must take them first), one command with the wrong source ("sas")
and one from the future (step k + 1000, stamp 1000 periods ahead): 2 rejections per step.
"""
import signal
import sys

import rclpy
from rclpy.signals import SignalHandlerOptions


def main():
    first, last = int(sys.argv[1]), int(sys.argv[2])
    from rsra_common import interfaces as I
    from rsra_msgs.msg import RotorState, SwashplateCommand
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('rsra_test_badcmd')
    pub_vib = node.create_publisher(SwashplateCommand, I.CMD_VIBRATION, I.qos('data'))
    wrong, future, valid = SwashplateCommand(), SwashplateCommand(), SwashplateCommand()
    done = set()

    def on_rotor(m):
        k = m.step
        if first <= k <= last and k not in done:
            done.add(k)
            period = I.stamp_ns_of(m) // k if k else 2_000_000
            I.fill_command(wrong, k, I.stamp_ns_of(m), 'sas', [0.0] * 4)
            I.fill_command(future, k + 1000, I.stamp_ns_of(m) + 1000 * period,
                           'vibration_controller', [0.0] * 4)
            pub_vib.publish(wrong)
            pub_vib.publish(future)
        I.fill_command(valid, k, I.stamp_ns_of(m), 'vibration_controller', [0.0] * 4)
        pub_vib.publish(valid)

    node.create_subscription(RotorState, I.ROTOR_STATE, on_rotor, I.qos('data'))
    node.get_logger().info('badcmd ready')
    while not stop:
        rclpy.spin_once(node, timeout_sec=0.1)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
