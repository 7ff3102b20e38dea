"""Receive one message and write it as JSON, then exit 0.

usage: sub.py <pkg/msg/Type> <topic> <out.json>
"""
import json
import os
import sys

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy

from msgjson import msg_class, to_dict


def main():
    type_name, topic, path = sys.argv[1:4]
    cls = msg_class(type_name)
    rclpy.init()
    node = rclpy.create_node('rsra_test_sub')
    got = []
    node.create_subscription(cls, topic, got.append,
                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    node.get_logger().info('subscribed')
    try:
        while rclpy.ok() and not got:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        return 1
    if got:
        with open(path + '.tmp', 'w') as f:
            json.dump(to_dict(got[0]), f)
        os.replace(path + '.tmp', path)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if got else 1


if __name__ == '__main__':
    sys.exit(main())
