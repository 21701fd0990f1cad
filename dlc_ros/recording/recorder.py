"""
In-process MCAP recorder for an rclpy node (what the ``recorder`` node runs).

Usage::

    rec = Recorder(node, 'run.mcap', topics=['/joint_states'],
                   metadata={'dlc_ros': {'variant': 'region'}})
    rec.start()             # the caller spins ``node``
    ...
    counts = rec.stop()     # {topic: TopicCount(type, received, written)}

Topics are subscribed when a publisher for them is discovered (the graph is
polled every ``discovery_period`` s, so topics appearing later are picked up;
``topics=None`` records every non-hidden topic).  Subscriptions are ``raw``:
the serialized CDR bytes go to the file untouched.  The requested QoS is
adapted to the publishers as ``ros2 bag record`` does (reliable /
transient_local only when every publisher offers it), and the publishers'
profiles are stored in the channel metadata (``offered_qos_profiles``).
"""

from dataclasses import dataclass
import fnmatch
import threading
import time

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.callback_groups import ReentrantCallbackGroup

from dlc_ros.recording import msgdefs
from dlc_ros.recording import qos_yaml
from dlc_ros.recording.mcap_sink import McapSink
from dlc_ros.recording.tap import read_spool


@dataclass
class TopicCount:
    """Per-topic result of a recording."""

    type_name: str
    received: int
    written: int


def _hidden(topic):
    return any(part.startswith('_') for part in topic.split('/') if part)


class Recorder:
    """Record topics seen by ``node`` to an MCAP file, rosbag2-compatible."""

    def __init__(self, node, output, topics=None, metadata=None, compression='zstd',
                 chunk_size=1 << 20, flush_period=1.0, discovery_period=0.5, depth=1000,
                 include_hidden=False, exclude=()):
        self._node = node
        self.output = str(output)
        self._wanted = None if not topics else {t if t.startswith('/') else '/' + t
                                                for t in topics}
        self._metadata = dict(metadata or {})
        self._sink_args = dict(compression=compression, chunk_size=chunk_size,
                               flush_period=flush_period)
        self._discovery_period = discovery_period
        self._depth = depth
        self._include_hidden = include_hidden
        # topics (or fnmatch patterns) a node records itself (dlc_ros.recording.tap)
        self._exclude = {t if t.startswith('/') else '/' + t for t in exclude}
        self._sink = None
        self._lock = threading.Lock()
        self._subs = {}  # topic -> subscription
        self._types = {}  # topic -> type name
        self._received = {}
        self._last_rx = {}  # topic -> DDS receive time (ns, system clock) of the last one
        self._skipped = {}  # topic -> why it is not recorded
        self._timer = None
        self._recording = False
        self._group = ReentrantCallbackGroup()
        #: the write error that stopped the recording (a full disk), or None
        self.failure = None

    # -- life cycle ---------------------------------------------------------
    def start(self):
        """Open the file, write the metadata and start discovering topics."""
        self._sink = McapSink(self.output, on_error=self._failed, **self._sink_args)
        for name, values in self._metadata.items():
            self._sink.add_metadata(name, values)
        self._recording = True
        self.discover()
        self._timer = self._node.create_timer(
            self._discovery_period, self.discover,
            callback_group=MutuallyExclusiveCallbackGroup())
        return self

    def _failed(self, exc):
        """Writer thread: writing failed; stop taking messages (the owner polls failure)."""
        with self._lock:
            self._recording = False
        self.failure = exc

    def add_metadata(self, name, values):
        """Write a metadata record now (e.g. the lap timing once it is known)."""
        self._sink.add_metadata(name, values)

    def merge(self, path):
        """
        Copy every message of a node's tap spool (dlc_ros.recording.tap) into this recording.

        Its channels keep their schema and offered QoS; the messages count
        as received and written.  Return (messages copied, spool complete).
        """
        channels, messages, complete = read_spool(path)
        ids = {}
        for cid, meta in channels.items():
            ids[cid] = self._sink.add_channel(meta['topic'], meta['type'], meta['definition'],
                                              meta['qos'], meta.get('type_hash'))
            self._types[meta['topic']] = meta['type']
            self._received.setdefault(meta['topic'], 0)
        for cid, log_time, publish_time, data in messages:
            self._sink.put(ids[cid], log_time, publish_time, data)
            self._received[channels[cid]['topic']] += 1
        return len(messages), complete

    def stop(self):
        """Stop subscribing, write everything received, finish the file; return counts."""
        with self._lock:
            self._recording = False
        if self._timer is not None:
            self._destroy(self._node.destroy_timer, self._timer)
            self._timer = None
        for sub in self._subs.values():
            self._destroy(self._node.destroy_subscription, sub)
        try:
            written = self._sink.close() if self._sink is not None else {}
        except RuntimeError:
            if self.failure is None:
                raise
            written = dict(self._sink.written)  # what reached the writer before the error
        return {topic: TopicCount(self._types[topic], self._received.get(topic, 0),
                                  written.get(topic, 0))
                for topic in self._types}

    @staticmethod
    def _destroy(fn, entity):
        try:
            fn(entity)
        except Exception:  # noqa: BLE001 - context already shut down by a signal
            pass

    # -- discovery ----------------------------------------------------------
    @property
    def started(self):
        """Tell whether start() opened the file."""
        return self._sink is not None

    @property
    def topics(self):
        """Topics subscribed so far."""
        return sorted(self._subs)

    def received(self):
        """Messages received so far per topic."""
        with self._lock:
            return dict(self._received)

    def last_received_ns(self):
        """Return {topic: DDS receive time (ns, system clock) of the last message taken}."""
        with self._lock:
            return dict(self._last_rx)

    def _wants(self, topic):
        if topic in self._subs or topic in self._skipped or any(
                fnmatch.fnmatchcase(topic, pattern) for pattern in self._exclude):
            return False
        if self._wanted is not None:
            return topic in self._wanted
        return self._include_hidden or not _hidden(topic)

    def discover(self):
        """Subscribe every wanted topic that has a publisher now."""
        if not self._recording:
            return
        for topic, types in self._node.get_topic_names_and_types():
            if not self._wants(topic):
                continue
            infos = self._node.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # no publisher yet: QoS unknown, try again later
            if len(types) != 1:
                self._skip(topic, f'has several types {types}')
                continue
            try:
                self._subscribe(topic, types[0], infos)
            except msgdefs.DefinitionError as exc:
                self._skip(topic, str(exc))

    def skipped(self):
        """Return {topic: reason} of the wanted topics that are not recorded."""
        return dict(self._skipped)

    def _skip(self, topic, reason):
        self._skipped[topic] = reason
        self._node.get_logger().warning(f'not recording {topic}: {reason}')

    def _subscribe(self, topic, type_name, infos):
        msg_class = msgdefs.message_class(type_name)
        definition = msgdefs.full_definition(type_name)
        header_first = msgdefs.starts_with_header(type_name)
        offered = [info.qos_profile for info in infos]
        type_hash = str(infos[0].topic_type_hash) if infos[0].topic_type_hash else None
        if type_hash and not type_hash.startswith('RIHS'):
            type_hash = None
        channel = self._sink.add_channel(topic, type_name, definition,
                                         qos_yaml.profiles_to_yaml(offered), type_hash)
        self._types[topic] = type_name
        self._received.setdefault(topic, 0)
        callback = self._make_callback(topic, channel, header_first)
        self._subs[topic] = self._node.create_subscription(
            msg_class, topic, callback, qos_yaml.adapt_request(offered, self._depth),
            callback_group=self._group, raw=True)
        self._node.get_logger().info(f'recording {topic} [{type_name}]')

    def _make_callback(self, topic, channel, header_first):
        clock = self._node.get_clock()

        def callback(data, info):
            rx = info.get('received_timestamp') or time.time_ns()
            log_time = clock.now().nanoseconds if clock.ros_time_is_active else rx
            publish_time = msgdefs.cdr_header_stamp_ns(data) if header_first else None
            if not publish_time:
                publish_time = info.get('source_timestamp') or log_time
            with self._lock:
                if not self._recording:
                    return
                self._received[topic] += 1
                self._last_rx[topic] = rx
                self._sink.put(channel, log_time, publish_time, data)

        return callback
