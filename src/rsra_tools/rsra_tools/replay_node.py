"""MCAP replay node (placeholder: starts, logs ready, spins)."""
import signal

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node


class ReplayNode(Node):

    def __init__(self):
        super().__init__('rsra_replay')
        self.get_logger().info('ready')


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(args=None):
    signal.signal(signal.SIGTERM, _sigterm)
    rclpy.init(args=args)
    node = None
    try:
        node = ReplayNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
