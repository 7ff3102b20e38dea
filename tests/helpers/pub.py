"""Publish one message (from a JSON file) repeatedly until interrupted.

usage: pub.py <pkg/msg/Type> <topic> <values.json>
"""
import json
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy

from msgjson import from_dict, msg_class


def main():
    type_name, topic, path = sys.argv[1:4]
    cls = msg_class(type_name)
    with open(path) as f:
        msg = from_dict(cls, json.load(f))
    rclpy.init()
    node = rclpy.create_node('rsra_test_pub')
    pub = node.create_publisher(cls, topic, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    node.create_timer(0.1, lambda: pub.publish(msg))
    node.get_logger().info('publishing')
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
