"""Replay node ``rsra_replay``: republish a recorded run's sensor topics and /clock.

``ros2 run rsra_tool_nodes replay BAG`` or ``... replay --ros-args -p bag:=BAG``

Parameters
----------
bag : str
    rosbag2 MCAP bag directory (or ``.mcap``); the first non-ROS argument
    also sets it. A truncated bag (recorder killed) is replayed as far as it
    goes.
rate : float
    Time scale (1.0 = recorded timing, 2.0 = twice as fast); 0 = as fast as
    possible, still in recorded order (the publishers' reliable history is
    as deep as the recording, so the writer never drops unacknowledged
    samples; a subscriber's own keep-last depth is its business).
topics : string[]
    Topics to republish (default ``interfaces.SENSOR_TOPICS`` plus ``/clock``).
wait_for_subscribers_s : float
    Wait up to this long for a subscriber on every sensor topic before
    starting (default 10 s); then start anyway with a warning.
settle_s : float
    Pause after the subscribers are seen (default 0.5 s): discovery matches
    the two ends at different times, and samples published before the
    subscriber has matched the publisher are lost to it.

Messages are republished as the recorded CDR bytes (``Publisher.publish(bytes)``),
never decoded, in header-stamp order (``/clock`` of a step before that step's
sensors), with the ``interfaces`` QoS. Exits 0 when the bag is done, 2 on a
bad bag.
"""
import signal
import sys
import time

import rclpy
import rclpy.executors
import rclpy.signals
from rclpy.duration import Duration
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from rsra_common import interfaces

from rsra_tools.bag.write import stamp_ns_from_cdr
from rsra_tool_nodes.recorder_node import msg_type_class

DEFAULT_TOPICS = (interfaces.CLOCK,) + tuple(interfaces.SENSOR_TOPICS)


# `rate:=0` (an integer) must be accepted for a float parameter.
_ANY_NUMBER = ParameterDescriptor(dynamic_typing=True)


class ReplayError(Exception):
    """A replay that cannot start (no bag, a bad parameter or bag); the message says why."""

    pass


def load_messages(bag, topics):
    """The recorded messages of ``topics`` in replay order.

    Parameters
    ----------
    bag : str or Path
        rosbag2 bag directory or ``.mcap`` (a truncated one is read as far as it goes).
    topics : sequence of str
        Topics to replay; their order breaks stamp ties (``/clock`` first by default).

    Returns
    -------
    msgs : list of (int, int, str, bytes)
        ``(stamp_ns, topic order, topic, raw CDR)``, sorted by stamp then topic order, the
        recorded order kept within a topic.
    msgtypes : dict
        Topic -> type name.
    truncated : bool
    missing : list of str
        Topics of ``topics`` with no message.

    Raises
    ------
    ReplayError
        If the bag cannot be read, or has none of the topics.
    """
    from pathlib import Path

    from rsra_tools.bag import read as bagio
    path = Path(bag)
    try:
        raws, msgtypes, _store, _custom, truncated, _warnings = bagio.read_raw(path)
    except bagio.BagError as err:
        raise ReplayError(str(err)) from None
    order = {t: i for i, t in enumerate(topics)}
    missing = [t for t in topics if not raws.get(t)]
    if len(missing) == len(topics):
        raise ReplayError(f'bag {path} has none of the replay topics: ' + ', '.join(topics))
    msgs = [(stamp_ns_from_cdr(raw), order[t], t, raw)
            for t in topics for raw in raws.get(t, ())]
    msgs.sort(key=lambda m: (m[0], m[1]))  # stable: recorded order within a topic
    return msgs, msgtypes, truncated, missing


class ReplayNode(Node):
    """The replay node (the module docstring gives its parameters)."""

    def __init__(self, bag_arg=None):
        super().__init__('rsra_replay')
        self.declare_parameter('bag', '')
        self.declare_parameter('rate', 1.0, _ANY_NUMBER)
        self.declare_parameter('topics', list(DEFAULT_TOPICS))
        self.declare_parameter('wait_for_subscribers_s', 10.0, _ANY_NUMBER)
        self.declare_parameter('settle_s', 0.5, _ANY_NUMBER)
        self.bag = self.get_parameter('bag').value or bag_arg or ''
        if not self.bag:
            raise ReplayError('no bag given: ros2 run rsra_tool_nodes replay BAG '
                              '(or --ros-args -p bag:=BAG)')
        self.rate = float(self.get_parameter('rate').value)
        if not self.rate >= 0:
            raise ReplayError(f'parameter rate must be >= 0, got {self.rate}')
        self.topics = list(self.get_parameter('topics').value)
        unknown = [t for t in self.topics if t not in interfaces.TOPICS]
        if unknown:
            raise ReplayError('parameter topics: not run topics: ' + ', '.join(unknown))
        self.msgs, msgtypes, truncated, missing = load_messages(self.bag, self.topics)
        if truncated:
            self.get_logger().warning(f'bag {self.bag} is truncated: replaying as far as it goes')
        if missing:
            self.get_logger().warning('bag has no messages on ' + ', '.join(missing))
        self.pubs = {}
        per_topic = {t: 0 for t in self.topics}
        for m in self.msgs:
            per_topic[m[2]] += 1
        for t in self.topics:
            # The contract's QoS (reliability, durability) with a history as
            # deep as the topic's recording: a slow reliable subscriber is
            # never overtaken by the writer dropping unacknowledged samples.
            qos = interfaces.qos('clock' if t == interfaces.CLOCK else 'data')
            qos.depth = max(qos.depth, per_topic[t])
            self.pubs[t] = self.create_publisher(msg_type_class(interfaces.TOPICS[t]), t, qos)
        self.get_logger().info(f'ready: {len(self.msgs)} messages from {self.bag} '
                               f'(rate {self.rate:g})')

    def wait_for_subscribers(self, executor):
        """Wait for a subscriber on every sensor topic, then ``settle_s`` more.

        Bounded by ``wait_for_subscribers_s``; past it a warning, and the replay starts anyway.

        Parameters
        ----------
        executor : rclpy.executors.Executor
            Spun (50-ms slices) while waiting.

        Returns
        -------
        bool
            True when every sensor topic had a subscriber, False on the timeout.
        """
        timeout = float(self.get_parameter('wait_for_subscribers_s').value)
        sensors = [self.pubs[t] for t in self.topics if t in interfaces.SENSOR_TOPICS]
        deadline = time.monotonic() + timeout
        while not all(p.get_subscription_count() for p in sensors):
            if time.monotonic() > deadline:
                self.get_logger().warning(f'no subscriber on every sensor topic after {timeout:g} '
                                          's; replaying anyway')
                return False
            executor.spin_once(timeout_sec=0.05)
        # The publisher sees the subscription before the subscriber has matched
        # the publisher; samples sent in between are lost to it. Let it settle.
        settle = time.monotonic() + float(self.get_parameter('settle_s').value)
        while time.monotonic() < settle:
            executor.spin_once(timeout_sec=0.05)
        return True

    def play(self):
        """Publish every message at the recorded timing over ``rate`` (0: at once); the count published."""
        pubs = self.pubs
        rate = self.rate
        n = 0
        if self.msgs:
            t0_stamp = self.msgs[0][0]
            t0 = time.monotonic()
            for stamp, _o, topic, raw in self.msgs:
                if rate > 0:
                    lag = t0 + (stamp - t0_stamp) * 1e-9 / rate - time.monotonic()
                    if lag > 0:
                        time.sleep(lag)
                pubs[topic].publish(bytes(raw))
                n += 1
        acked = all(p.wait_for_all_acked(Duration(seconds=5.0)) for p in pubs.values())
        counts = {}
        for _s, _o, topic, _r in self.msgs:
            counts[topic] = counts.get(topic, 0) + 1
        self.get_logger().info(f'done: published {n} messages ('
                               + ', '.join(f'{t} {c}' for t, c in counts.items())
                               + ('' if acked else '; not all acknowledged') + ')')
        return n


def _sigterm(signum, frame):
    raise KeyboardInterrupt


def main(args=None):
    """Entry point of ``ros2 run rsra_tool_nodes replay [BAG]``: replay the bag, then exit.

    Parameters
    ----------
    args : list of str, optional
        The command line, program name first (default ``sys.argv``); its first non-ROS,
        non-option argument is the bag unless the ``bag`` parameter is set.

    Returns
    -------
    int
        0 when the bag is done (or on a stop signal), 2 when the replay is refused
        (:class:`ReplayError`: no bag, a bad ``rate`` or ``topics``, an unreadable bag).
    """
    from rsra_common.procwatch import STOP_SIGNALS, watch_parent
    for sig in STOP_SIGNALS:
        signal.signal(sig, _sigterm)
    watch_parent()
    argv = sys.argv if args is None else args
    rclpy.init(args=argv, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    plain = [a for a in remove_ros_args(argv)[1:] if not a.startswith('-')]
    node = None
    rc = 0
    try:
        node = ReplayNode(plain[0] if plain else None)
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        node.wait_for_subscribers(executor)
        node.play()
    except ReplayError as err:
        rclpy.logging.get_logger('rsra_replay').error(str(err))
        rc = 2
    except KeyboardInterrupt:
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    raise SystemExit(main())
