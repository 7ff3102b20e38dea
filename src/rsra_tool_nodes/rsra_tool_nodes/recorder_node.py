"""MCAP recorder node ``rsra_recorder``: every run topic, raw CDR, into a rosbag2 bag.

``ros2 run rsra_tool_nodes recorder --ros-args -p bag_dir:=runs/r1``

Parameters
----------
bag_dir : str
    Bag directory to create (default ``runs/<YYYYmmdd-HHMMSS>``). An existing
    non-empty directory is refused (error, exit 2): a recorded bag is never
    overwritten.
topics : string[]
    Topics to record (default every topic of ``rsra_common.interfaces.TOPICS``).
chunk_period_s, chunk_kib : float, int
    MCAP chunk policy: a chunk is closed and flushed every ``chunk_period_s``
    (0.1 s) or ``chunk_kib`` (256 KiB), whichever first; a SIGKILLed recording
    loses at most that much.
wait_for_publishers : string[]
    ``"<topic>:<count>"`` entries (recorded topics): before ``ready`` (and before
    subscribing to the other topics) wait until this recorder has matched that many
    publishers of each, at most ``wait_for_publishers_timeout_s`` (60 s; then a warning
    and on). ``rsra run`` and the launch file list the controller's and the SAS's
    topics: the simulator waits for the recorder's subscriptions to *its* topics, so
    without this a slow discovery between recorder and controller could leave the
    controller's topics out of the bag.
stop_drain_s : float
    See SIGINT below (5 s).
fault_drop_every_n : int
    Fault injection (tests): drop every N-th message received (0: off); the dropped ones
    are neither counted nor recorded, as if DDS had lost them.
live.port, live.host, live.http_port, live.duration_s, live.step_rate_hz, live.authority_rad, live.link_topic, live.nice
    The live view (``rsra run --live``, ``live:=true``; :mod:`rsra_live.attach`): a
    Foxglove WebSocket server in a child process, fed through a pipe with the messages
    recorded here, so it adds no DDS reader to the graph. Off unless ``live.port`` is
    set; a port in use is refused before the bag is created (exit 2).

Behaviour
---------
* Subscriptions are ``raw=True`` (the CDR bytes as received, never decoded)
  with ``interfaces.qos("record")`` (reliable, keep-last 2000). The DDS
  callbacks only count and enqueue; a writer thread writes the bag
  (:class:`rsra_tools.bag.write.RunBagWriter`), so disk I/O never stalls the
  executor.
* ``ready`` is logged once every subscription exists and the ``wait_for_publishers``
  are matched (a lockstep simulator waits for the recorder's subscription counts before
  step 0, and those subscriptions are made last).
* A message byte-identical to the previous one on its topic is a protocol repeat (the
  simulator repeats step 0 until every peer answered; a peer answers a repeat with the same
  command): it is counted (logged at the end) but not recorded, so the bag holds one message
  per step and the received counts are the recorded ones.
* Log time of each message = its header stamp (simulation time; see
  :mod:`rsra_tools.bag.write`).
* SIGINT/SIGTERM/SIGHUP, or the death of the parent process: go on recording until no
  recorded topic has a publisher left, at most ``stop_drain_s`` (5 s; 0 = stop at once),
  then drain the queue, write the received counts into the bag's ``custom_data``
  (``rsra.received_counts``), finalize (MCAP summary and index, ``metadata.yaml``), exit 0.
  The wait is for a stop that reaches every node at once (Ctrl-C in a terminal, ``ros2
  launch``'s shutdown): the simulator then still publishes its last step and final status
  and waits (at most 4 s; Fast DDS acknowledges on its heartbeat, up to 3 s) until the
  readers acknowledged them, then exits. Stopped after its producers (``rsra run``), the
  recorder finds no publisher and finalizes at once.
"""
import importlib
import queue
import signal
import sys
import threading
import time
from pathlib import Path

import rclpy
import rclpy.executors
import rclpy.signals
from rclpy.executors import ExternalShutdownException
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from rsra_common import interfaces
from rsra_common.procwatch import STOP_SIGNALS, ignore_stop_signals, watch_parent

from rsra_tools.bag.write import BagDirError, RunBagWriter

_STOP = object()


def msg_type_class(type_name: str):
    """The rclpy message class of a type name.

    Parameters
    ----------
    type_name : str
        ``'<package>/msg/<Name>'``, e.g. ``'rsra_msgs/msg/FuselageAccel'``.

    Returns
    -------
    type

    Raises
    ------
    ValueError
        If ``type_name`` does not have three ``/``-separated parts.
    ImportError, AttributeError
        If the package's ``msg`` module or the class does not exist.
    """
    pkg, _, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


# `rate:=0` (an integer) must be accepted for a float parameter.
_ANY_NUMBER = ParameterDescriptor(dynamic_typing=True)


class RecorderNode(Node):
    """The recorder node (the module docstring gives its parameters and behaviour)."""

    def __init__(self):
        super().__init__('rsra_recorder')
        self.declare_parameter('bag_dir', '')
        self.declare_parameter('topics', list(interfaces.TOPICS))
        self.declare_parameter('chunk_period_s', 0.1, _ANY_NUMBER)
        self.declare_parameter('chunk_kib', 256)
        self.declare_parameter('stop_drain_s', 5.0, _ANY_NUMBER)
        self.declare_parameter('fault_drop_every_n', 0)
        self.drop_every = int(self.get_parameter('fault_drop_every_n').value)
        if self.drop_every < 0:
            raise BagDirError(f'parameter fault_drop_every_n: must be >= 0, got {self.drop_every}')
        self.stop_drain_s = float(self.get_parameter('stop_drain_s').value)
        if not 0.0 <= self.stop_drain_s <= 60.0:
            raise BagDirError(f'parameter stop_drain_s: {self.stop_drain_s:g} s is not in '
                              '[0, 60]')
        bag_dir = self.get_parameter('bag_dir').value or str(
            Path('runs') / time.strftime('%Y%m%d-%H%M%S'))
        topics = list(self.get_parameter('topics').value or interfaces.TOPICS)
        unknown = [t for t in topics if t not in interfaces.ALL_TOPICS]
        if unknown:
            raise BagDirError('parameter topics: not run topics: ' + ', '.join(unknown)
                              + ' (known: ' + ', '.join(interfaces.ALL_TOPICS) + ')')
        self.declare_parameter('wait_for_publishers', [''])
        self.declare_parameter('wait_for_publishers_timeout_s', 60.0, _ANY_NUMBER)
        self.wait_for = _wait_for_publishers(self.get_parameter('wait_for_publishers').value,
                                             topics)
        self.wait_timeout_s = float(self.get_parameter('wait_for_publishers_timeout_s').value)
        if not self.wait_timeout_s > 0.0:
            raise BagDirError('parameter wait_for_publishers_timeout_s: must be > 0, got '
                              f'{self.wait_timeout_s:g}')
        self.live = _attach_live(self)       # before the bag: a port in use leaves no bag
        try:
            self.writer = RunBagWriter(
                bag_dir, topics, chunk_bytes=int(self.get_parameter('chunk_kib').value) * 1024,
                chunk_period_s=float(self.get_parameter('chunk_period_s').value))
        except BagDirError as err:
            if self.live is not None:
                self.live.close()
            raise BagDirError(f'parameter {err}') from None
        if not self.writer.small_chunks:
            self.get_logger().warning('this rosbags version has no close_chunk(): 1 MiB '
                                      'chunks (a killed recording loses more)')
        self.bag_dir = bag_dir
        self.received = {t: 0 for t in topics}
        self.repeats = {t: 0 for t in topics}     # byte-identical repeats, not recorded
        self._queue = queue.SimpleQueue()
        self._error = None
        self._thread = threading.Thread(target=self._write_loop, name='bag-writer', daemon=True)
        self._thread.start()
        # The waited-for topics first; the rest (which the simulator watches) once matched.
        self._subs = []
        self._later = [t for t in topics if t not in self.wait_for]
        for t in topics:
            if t in self.wait_for:
                self._subscribe(t)

    def _subscribe(self, topic):
        self._subs.append(self.create_subscription(
            msg_type_class(interfaces.ALL_TOPICS[topic]), topic, self._callback(topic),
            interfaces.qos('record'), raw=True))

    def wait_and_subscribe(self, stopped) -> bool:
        """Wait for ``wait_for_publishers`` (bounded), subscribe the other topics, log ``ready``.

        Past ``wait_for_publishers_timeout_s`` it warns with what is missing and subscribes anyway.

        Parameters
        ----------
        stopped : callable
            ``stopped()`` true (a stop signal) ends the wait early, before subscribing.

        Returns
        -------
        bool
            False if stopped during the wait, else True.
        """
        by_topic = {sub.topic_name: sub for sub in self._subs}
        deadline = time.monotonic() + self.wait_timeout_s

        def missing():
            return [f'{n} publisher(s) of {t} (have {by_topic[t].get_publisher_count()})'
                    for t, n in self.wait_for.items() if by_topic[t].get_publisher_count() < n]
        while missing() and time.monotonic() < deadline:
            if stopped():
                return False
            time.sleep(0.02)
        if missing():
            self.get_logger().warning(f'not matched within {self.wait_timeout_s:g} s: '
                                      + '; '.join(missing()) + '; recording anyway')
        for t in self._later:
            self._subscribe(t)
        self.get_logger().info(f'ready: recording {len(self._subs)} topics to {self.bag_dir}')
        return True

    def _callback(self, topic):
        put = self._queue.put
        received = self.received
        repeats = self.repeats
        last = [b""]
        live = self.live.offer if self.live is not None else None
        every = self.drop_every
        seen = [0]

        def cb(raw):
            if every:
                seen[0] += 1
                if seen[0] % every == 0:
                    return              # fault injection: lost on the way
            if raw == last[0]:
                # The same bytes again on one topic: a repeat by protocol (the simulator
                # repeats step 0 until every peer answered; a peer answers a repeat with the
                # same command). Recorded once, so the bag holds one message per step.
                repeats[topic] += 1
                return
            last[0] = raw
            received[topic] += 1
            put((topic, raw))
            if live is not None:
                live(topic, raw)
        return cb

    def _write_loop(self):
        get = self._queue.get
        writer = self.writer
        try:
            while True:
                try:
                    item = get(timeout=0.02)
                except queue.Empty:
                    writer.tick()
                    continue
                if item is _STOP:
                    return
                writer.write(item[0], item[1])
                writer.tick()
        except Exception as err:  # noqa: BLE001 - reported at finalize
            self._error = err

    def producers(self) -> int:
        """Publishers (other than this node, which has none) of the recorded topics."""
        return sum(sub.get_publisher_count() for sub in self._subs)

    def drain(self, fast, bound_s: float) -> None:
        """After a stop signal: record on until every producer has gone, at most ``bound_s``.

        Parameters
        ----------
        fast : rsra_common.fastspin.SubscriptionSpinner
            The recording spinner (spun in 20-ms slices).
        bound_s : float
            Longest wait [s]; <= 0 returns at once. A warning when producers are still there.
        """
        if bound_s <= 0.0 or not self._subs:
            return
        t0 = time.monotonic()
        if self.producers():
            self.get_logger().info(f'stopping: recording on until the {self.producers()} '
                                   f'publisher(s) of the recorded topics are gone (at most '
                                   f'{bound_s:g} s)')
        while self.producers() and time.monotonic() - t0 < bound_s:
            fast.spin_once(0.02)
        if self.producers():
            self.get_logger().warning(f'stopping with {self.producers()} publisher(s) of the '
                                      f'recorded topics still there after {bound_s:g} s')

    def finalize(self):
        """Stop the writer thread after the queue is drained, write summary and metadata; True unless the writer failed."""
        for sub in self._subs:
            self.destroy_subscription(sub)
        self._subs = []
        self._queue.put(_STOP)
        self._thread.join(timeout=30)
        if self._error is not None:
            self.get_logger().error(f'bag writer failed: {self._error}')
        self.writer.close(self.received)
        if self.live is not None:       # after the bag is safe
            self.live.close()
        total = sum(self.received.values())
        rep = {t: n for t, n in self.repeats.items() if n}
        self.get_logger().info(f'bag finalized: {self.bag_dir} ({total} messages: '
                               + ', '.join(f'{t} {n}' for t, n in self.received.items()) + ')'
                               + (f'; repeats not recorded: {rep}' if rep else ''))
        return self._error is None


def _attach_live(node):
    """The live view (parameters ``live.*``, off unless ``live.port``): a server process
    fed the recorder's own messages, so it adds no DDS reader to the graph."""
    from rsra_common.node_common import ParamError
    from rsra_live.attach import PipedLive, declare_live
    try:
        cfg = declare_live(node, 'live.', default_port=0)
    except ParamError as err:
        raise BagDirError(str(err)) from None
    if cfg is None:
        return None
    from rsra_tools.live.server import PortInUse     # the server's imports only when on
    try:
        return PipedLive(node, cfg)
    except ParamError as err:
        raise BagDirError(str(err)) from None
    except (PortInUse, RuntimeError) as err:
        raise BagDirError(f'live view: {err}') from None


def _wait_for_publishers(entries, topics) -> dict[str, int]:
    try:
        return interfaces.parse_topic_counts(entries, topics)
    except ValueError as exc:
        raise BagDirError(f'parameter wait_for_publishers: {exc}') from None


#: the signals received (the recorder acts on the first only)
_signalled: list[int] = []


def _sigterm(signum, frame):
    # A flag the loop polls, not an exception: a KeyboardInterrupt raised between taking a
    # message and queueing it would lose that message. Repeats are ignored from now on
    # (Ctrl-C reaches a node under ros2 launch twice, and launch escalates to SIGTERM
    # after 5 s): the drain and finalization the first one started run to their end.
    _signalled.append(signum)
    ignore_stop_signals()


def main(args=None):
    """Entry point of ``ros2 run rsra_tool_nodes recorder``: record until stopped, then finalize.

    Parameters
    ----------
    args : list of str, optional
        ROS arguments for ``rclpy.init``.

    Returns
    -------
    int
        0 with the bag finalized (also when stopped before ``ready``); 1 when the bag writer
        failed; 2 when a parameter or the bag directory is refused (no bag written).
    """
    for sig in STOP_SIGNALS:  # SIGINT even if started with it ignored (shell &)
        signal.signal(sig, _sigterm)
    watch_parent()  # the parent died (even SIGKILLed): finalize the bag and go
    # Own SIGINT handling (a flag) keeps the context valid while
    # the bag is finalized, so the final log line still reaches /rosout.
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    rc = 0
    try:
        try:
            node = RecorderNode()
        except BagDirError as err:
            rclpy.logging.get_logger('rsra_recorder').error(str(err))
            print(f'rsra_recorder: {err}', file=sys.stderr)
            return 2
        # SingleThreadedExecutor: rclpy 9.1's experimental EventsExecutor was
        # seen to spin at 100 % CPU without delivering raw subscriptions.
        if not node.wait_and_subscribe(lambda: bool(_signalled)):
            return rc   # stopped before ready (finally: an empty, finalized bag)
        executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        # Hot path: one preallocated wait set on the recorded topics that drains every ready
        # message (rclpy's executor rebuilds its wait set per message: several times the
        # cost, which a CPU-starved recorder cannot afford at 9 topics x 500 Hz). The
        # executor serves parameter services and graph events when idle or every 2000.
        from rsra_common.fastspin import SubscriptionSpinner
        fast = SubscriptionSpinner(node, node._subs, executor)
        n = 0
        while not _signalled:  # bounded waits: the stop flag is seen within 0.1 s
            got = fast.spin_once(0.1)
            n += got
            if not got or n >= 2000:
                n = 0
                executor.spin_once(timeout_sec=0)
        node.drain(fast, node.stop_drain_s)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        ignore_stop_signals()   # also when stopping for another reason than a signal
        if node is not None:
            rc = 0 if node.finalize() else 1
            node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == '__main__':
    raise SystemExit(main())
