"""Print, as JSON, the nodes subscribed to each of the given topics (joins ROS_DOMAIN_ID).

``python graph_probe.py TOPIC... [--settle S]``: waits until every topic has a subscriber and
the counts have been stable for S seconds (discovery done), at most 60 s."""
import json
import sys
import time

import rclpy


def main(argv):
    settle = 1.0
    if "--settle" in argv:
        i = argv.index("--settle")
        settle = float(argv[i + 1])
        argv = argv[:i] + argv[i + 2:]
    rclpy.init()
    node = rclpy.create_node("graph_probe")
    deadline = time.monotonic() + 60
    last, since = None, time.monotonic()
    try:
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
            now = {t: sorted(i.node_name for i in node.get_subscriptions_info_by_topic(t))
                   for t in argv}
            if now != last:
                last, since = now, time.monotonic()
            elif all(now.values()) and time.monotonic() - since >= settle:
                break
        print(json.dumps(last), flush=True)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
