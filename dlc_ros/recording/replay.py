"""
In-process MCAP replay for an rclpy node (what the ``replay`` node runs).

Usage::

    rp = Replayer(node, 'run.mcap', rate=2.0, topics=['/joint_states'])
    rp.wait_for_subscribers(5.0)      # optional: avoid losing the first messages
    counts = rp.play()                # blocking; or rp.start() ... rp.join()

Messages are published as the recorded serialized bytes (no
deserialisation), in log-time order, with the recorded spacing divided by
``rate``.  Publishers use the QoS recorded in the channel metadata
(``offered_qos_profiles``) as ``ros2 bag play`` does.  With ``clock`` a
``rosgraph_msgs/Clock`` carrying the log time is published (at most
``clock_rate`` Hz), and a recorded ``/clock`` topic is then not replayed.
A truncated recording plays up to its last complete chunk.
"""

import threading
import time

from dlc_ros.contract import CLOCK
from dlc_ros.recording import msgdefs
from dlc_ros.recording import qos_yaml
from dlc_ros.recording.reader import read_recording

CLOCK_TOPIC = CLOCK


class Replayer:
    """Play a recording back onto its topics through ``node``."""

    def __init__(self, node, path, rate=1.0, topics=None, start=0.0, clock=False,
                 clock_rate=100.0, loop=False):
        if not rate > 0.0:
            raise ValueError(f'rate must be > 0, got {rate}')
        if start < 0.0:
            raise ValueError(f'start offset must be >= 0 s, got {start}')
        if clock and not clock_rate > 0.0:
            raise ValueError(f'clock rate must be > 0 Hz, got {clock_rate}')
        self._node = node
        self.rate = float(rate)
        self.loop = loop
        self._clock_period_ns = int(1e9 / clock_rate) if clock else None
        wanted = None if not topics else {t if t.startswith('/') else '/' + t for t in topics}
        self.recording = read_recording(path, topics=wanted)
        messages = sorted(self.recording.messages, key=lambda m: m.log_time)
        if clock:
            messages = [m for m in messages if m.topic != CLOCK_TOPIC]
        if messages:
            first = messages[0].log_time + int(start * 1e9)
            messages = [m for m in messages if m.log_time >= first]
        self.messages = messages
        self.published = {}
        self._publishers = {}
        for channel in self.recording.channels.values():
            if wanted is not None and channel.topic not in wanted:
                continue
            if clock and channel.topic == CLOCK_TOPIC:
                continue
            if channel.topic in self._publishers:
                continue
            schema = self.recording.schemas[channel.schema_id]
            offered = qos_yaml.profiles_from_yaml(channel.metadata.get('offered_qos_profiles'))
            self._publishers[channel.topic] = node.create_publisher(
                msgdefs.message_class(schema.name), channel.topic,
                qos_yaml.adapt_offer(offered, depth=100))
            self.published[channel.topic] = 0
        self._clock_pub = None
        if clock:
            from rosgraph_msgs.msg import Clock
            self._clock_msg = Clock
            self._clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, 100)
        self._stop = threading.Event()
        self._thread = None

    @property
    def topics(self):
        """Topics this replay publishes (without /clock)."""
        return sorted(self._publishers)

    @property
    def duration(self):
        """Return the recorded span of the selected messages in s (before the rate)."""
        if not self.messages:
            return 0.0
        return (self.messages[-1].log_time - self.messages[0].log_time) * 1e-9

    def wait_for_subscribers(self, timeout):
        """Wait until every publisher (and /clock) has a subscriber or ``timeout`` s pass."""
        deadline = time.monotonic() + timeout
        pubs = list(self._publishers.values())
        if self._clock_pub is not None:
            pubs.append(self._clock_pub)
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in pubs):
                return True
            if self._stop.wait(0.02):
                return False
        return False

    def _publish_clock(self, log_time):
        msg = self._clock_msg()
        msg.clock.sec, msg.clock.nanosec = divmod(int(log_time), 1_000_000_000)
        self._clock_pub.publish(msg)

    def _play_once(self):
        if not self.messages:
            return
        base = self.messages[0].log_time
        wall0 = time.monotonic()
        last_clock = None
        for msg in self.messages:
            target = wall0 + (msg.log_time - base) * 1e-9 / self.rate
            delay = target - time.monotonic()
            if delay > 0.0 and self._stop.wait(delay):
                return
            if self._stop.is_set():
                return
            try:
                if self._clock_pub is not None and (
                        last_clock is None or msg.log_time - last_clock >= self._clock_period_ns):
                    self._publish_clock(msg.log_time)
                    last_clock = msg.log_time
                self._publishers[msg.topic].publish(msg.data)
            except Exception:  # noqa: BLE001 - a signal shut the context down mid-replay
                if self._node.context.ok():
                    raise
                self._stop.set()
                return
            self.published[msg.topic] += 1

    def play(self):
        """Publish every selected message with the recorded timing; return counts."""
        while True:
            self._play_once()
            if not self.loop or self._stop.is_set():
                return dict(self.published)

    def start(self):
        """Play in a background thread."""
        self._thread = threading.Thread(target=self.play, name='mcap-replay', daemon=True)
        self._thread.start()
        return self

    def join(self, timeout=None):
        """Wait for a background replay; return True when it has ended."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    def stop(self):
        """Stop playing (returns at once; join() waits for the thread)."""
        self._stop.set()
