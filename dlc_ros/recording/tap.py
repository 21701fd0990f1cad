"""
In-process recording of a node's own per-step outputs (parameter ``record_tap``).

With a recorder, every per-step topic has a reader in another process, and
every DDS write to it costs the writing node 40-85 us of CPU (waking the
other process, docs/realtime.md): six more writes per step for the
controller, four for the simulator, plus the recorder's own work for each.
A tap is rosbag2's in-process recording done by the node itself: the node
appends the bytes it already serialized for a topic to a spool file, and
the recorder leaves those topics out (``recorder --tapped TOPIC ...``) and
copies the spool into its MCAP when it stops (``recorder --merge FILE ...``),
so the run is one recording as before.

The spool is written by the publishing thread itself, one ``write`` of the
packed records every BATCH_PERIOD s (a few us per message, no thread: an
MCAP writer thread in the node held the GIL for whole batches and delayed
the control step), and ends with an end record at :meth:`Tap.close`; a
killed node leaves a spool readable up to its last batch.  Record layout
(little endian): ``C`` u16 id, u32 length, JSON (topic, type, definition,
offered QoS YAML, type hash); ``M`` u16 channel, i64 log time, i64 publish
time, u32 length, CDR bytes; ``E``.  Log time is the system clock at the
publish (the recorder's is the receive time, microseconds later), publish
time the header stamp, as the recorder does.

A tapped publisher still publishes to its live subscribers (the simulator,
a viewer); its ``get_subscription_count`` counts the tap as one, so the
node's "publish only to matched subscriptions" builds the message.
"""

import json
import struct
import time

from dlc_ros.contract import (CLOCK, COMMANDS, DESIRED, ESTIMATED_ERROR_PREFIX, JOINT_STATES,
                              LEARNING_STATE, LEARNING_STATE_STAMPED, POSE, SIM_JACOBIAN,
                              TRACKING_ERROR)
from dlc_ros.recording import msgdefs
from dlc_ros.recording import qos_yaml

MAGIC = b'DLCTAP1\n'
BATCH_PERIOD = 0.02  # s between two writes of the spool (what a killed node loses)
_CHANNEL = struct.Struct('<cHI')
_MESSAGE = struct.Struct('<cHqqI')


class TapError(ValueError):
    """A file that is not a tap spool."""


class Tap:
    """The spool of one node: ``wrap`` its per-step publishers, ``close`` at the end."""

    def __init__(self, path, on_error=None):
        self.path = str(path)
        self.on_error = on_error  # called once with the reason when the spool fails
        self.failed = ''          # that reason; the tap then stops, the node goes on
        self._file = open(self.path, 'wb')
        self._file.write(MAGIC)
        self._pending = []
        self._next_write = 0.0
        self.written = {}  # topic -> messages
        self._topics = []
        self.closed = False

    def wrap(self, publisher, type_name, node=None):
        """
        Return ``publisher`` with its messages also spooled here.

        ``node`` (the publisher's): its graph gives the topic type hash the
        recorder stores too (rosbag2's ``topic_type_hash``).
        """
        topic = publisher.topic_name
        meta = dict(topic=topic, type=type_name, definition=msgdefs.full_definition(type_name),
                    qos=qos_yaml.profiles_to_yaml([publisher.qos_profile]),
                    type_hash=_type_hash(node, topic))
        body = json.dumps(meta).encode('utf-8')
        cid = len(self._topics)
        self._topics.append(topic)
        self.written[topic] = 0
        if not self.closed:
            self._pending.append(_CHANNEL.pack(b'C', cid, len(body)) + body)
            self._write()
        return TappedPublisher(publisher, self, cid, msgdefs.starts_with_header(type_name))

    def put(self, cid, data, header_first):
        """Spool one serialized message of channel ``cid``; write the batch when due."""
        if self.closed:
            return  # the node's last words (shutdown) go to the live subscribers only
        now = time.time_ns()
        stamp = msgdefs.cdr_header_stamp_ns(data) if header_first else None
        self._pending.append(_MESSAGE.pack(b'M', cid, now, stamp or now, len(data)))
        self._pending.append(bytes(data))
        self.written[self._topics[cid]] += 1
        mono = time.monotonic()
        if mono >= self._next_write:
            self._next_write = mono + BATCH_PERIOD
            self._write()

    def _write(self):
        # A full disk or a lost mount must not reach the publisher's caller (the
        # command path): the tap stops, says why once, and the node goes on.
        try:
            self._file.write(b''.join(self._pending))
            self._file.flush()
        except OSError as exc:
            self._fail(f'record_tap {self.path}: {exc}; the in-process recording stopped '
                       '(the spool is cut here, the topics are still published)')
        self._pending.clear()

    def _fail(self, reason):
        self.closed = True
        if not self.failed:
            self.failed = reason
            try:
                self._file.close()
            except OSError:
                pass
            if self.on_error is not None:
                self.on_error(reason)

    def close(self):
        """Write what is pending and the end record; return {topic: messages spooled}."""
        if not self.closed:
            self.closed = True
            self._pending.append(b'E')
            self._write()
            if not self.failed:
                try:
                    self._file.close()
                except OSError as exc:
                    self._fail(f'record_tap {self.path}: {exc}')
        return dict(self.written)


class TappedPublisher:
    """An rclpy publisher of serialized messages whose every message is also spooled."""

    def __init__(self, publisher, tap, cid, header_first):
        from dlc_ros.ros.topics import bytes_publisher, subscription_counter
        self._pub = publisher
        self._tap = tap
        self._cid = cid
        self._header_first = header_first
        self._live = subscription_counter(publisher)
        self._publish = bytes_publisher(publisher)

    def get_subscription_count(self):
        """Return the live subscriptions plus one: the tap reads every message."""
        return self._live() + 1

    def publish(self, data):
        """Publish the serialized ``data`` to the live subscriptions if any, then spool it."""
        if self._live():
            self._publish(data)   # the live topic first: the command must not wait
        self._tap.put(self._cid, data, self._header_first)

    def __getattr__(self, name):
        """Everything else (topic_name, wait_for_all_acked, ...) is the publisher's."""
        return getattr(self._pub, name)


def read_spool(path):
    """
    Return (channels {id: meta dict}, messages [(id, log, publish, bytes)], complete).

    ``complete``: the end record was reached (the node closed the tap); a
    cut tail (a killed node, a batch being written) ends the list quietly.
    """
    with open(path, 'rb') as f:
        buf = f.read()
    if not buf.startswith(MAGIC):
        raise TapError(f'{path} is not a tap spool (bad magic)')
    channels, messages, pos, size = {}, [], len(MAGIC), len(buf)
    while pos < size:
        kind = buf[pos:pos + 1]
        if kind == b'E':
            return channels, messages, True
        if kind == b'C' and pos + _CHANNEL.size <= size:
            _, cid, n = _CHANNEL.unpack_from(buf, pos)
            end = pos + _CHANNEL.size + n
            if end > size:
                break
            channels[cid] = json.loads(buf[pos + _CHANNEL.size:end])
        elif kind == b'M' and pos + _MESSAGE.size <= size:
            _, cid, log, pub, n = _MESSAGE.unpack_from(buf, pos)
            end = pos + _MESSAGE.size + n
            if end > size:
                break
            messages.append((cid, log, pub, buf[pos + _MESSAGE.size:end]))
        else:
            break
        pos = end
    return channels, messages, False


def _type_hash(node, topic):
    """Return the RIHS type hash of ``topic`` from ``node``'s graph, or None."""
    if node is None:
        return None
    for info in node.get_publishers_info_by_topic(topic):
        text = str(info.topic_type_hash) if info.topic_type_hash else ''
        if text.startswith('RIHS'):
            return text
    return None


def tapped_topics():
    """
    Return the topics the controller and the simulator tap (``recorder --tapped``).

    The estimated errors as a prefix pattern (one topic per module, their
    number depends on the arm): ``/dlc_controller/estimated_error/*``.
    """
    return [str(t) for t in (COMMANDS, DESIRED, TRACKING_ERROR)] + [
        ESTIMATED_ERROR_PREFIX + '*'] + [str(t) for t in (
            LEARNING_STATE, LEARNING_STATE_STAMPED, JOINT_STATES, POSE, CLOCK, SIM_JACOBIAN)]
