"""
Thread-safe MCAP writer in rosbag2's layout (no rclpy here).

Messages are queued by the subscription callbacks (a cheap ``put``: a deque
append, no thread wake-up per message) and written by one writer thread,
which takes the whole queue every ``batch_period`` s, so a slow compression
never stalls the executor and every queued message is written before
:meth:`McapSink.close` returns (counts received == counts written).  Memory
stays bounded: ``put`` blocks while ``max_queue`` entries wait and the open
chunk is at most ``chunk_size`` bytes before it is compressed and written.

Crash safety: every ``flush_period`` seconds the open chunk is closed and the
file flushed, so after a SIGKILL, or a write error such as a full disk, the
file holds complete chunks up to the last flush followed by at most one
partial record;
:func:`dlc_ros.recording.reader.read_recording` reads such a file with the
non-seeking stream reader and stops at the truncated tail.  A write error
stops the writer thread: :attr:`McapSink.error` tells it, ``on_error(exc)``
(once, from the writer thread) lets the owner react, later messages are
dropped (:meth:`put` returns False) and :meth:`close` leaves the file as it
is on disk instead of writing a summary it cannot write.
"""

import collections
import threading
import time

from mcap.well_known import MessageEncoding, Profile, SchemaEncoding
from mcap.writer import CompressionType, Writer

COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
               'none': CompressionType.NONE}
LIBRARY = 'dlc_ros.recording'
_STOP = object()


class McapSink:
    """One MCAP file being written: schemas, channels, messages and metadata."""

    def __init__(self, path, compression='zstd', chunk_size=1 << 20, flush_period=1.0,
                 max_queue=100_000, on_error=None, batch_period=0.02):
        if compression not in COMPRESSION:
            raise ValueError(f'compression {compression!r} not one of {sorted(COMPRESSION)}')
        if chunk_size < 1024 or flush_period <= 0.0 or max_queue < 1:
            raise ValueError('chunk_size >= 1024 B, flush_period > 0 s and max_queue >= 1 needed')
        self.path = str(path)
        self._file = open(self.path, 'wb')
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=COMPRESSION[compression])
        self._writer.start(profile=Profile.ROS2, library=LIBRARY)
        self._file.flush()  # the header is on disk from the start
        self._lock = threading.Lock()
        self._schemas = {}
        self._channels = {}  # id -> topic
        self.written = {}  # topic -> count
        self._queue = collections.deque()
        self._max_queue = max_queue
        self._wake = threading.Event()   # close(), or a full queue: write now
        self._room = threading.Condition()
        self._batch_period = batch_period
        self._flush_period = flush_period
        self._closed = False
        self._error = None
        self._on_error = on_error
        self._thread = threading.Thread(target=self._run, name='mcap-writer', daemon=True)
        self._thread.start()

    def add_channel(self, topic, type_name, definition, offered_qos_yaml, type_hash=None):
        """Register a topic (schema once per type); return its channel id."""
        metadata = {'offered_qos_profiles': offered_qos_yaml}
        if type_hash:
            metadata['topic_type_hash'] = type_hash
        with self._lock:
            schema_id = self._schemas.get(type_name)
            if schema_id is None:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding=SchemaEncoding.ROS2,
                    data=definition.encode('utf-8'))
                self._schemas[type_name] = schema_id
            channel_id = self._writer.register_channel(
                topic=topic, message_encoding=MessageEncoding.CDR, schema_id=schema_id,
                metadata=metadata)
            self._channels[channel_id] = topic
            self.written.setdefault(topic, 0)
        return channel_id

    @property
    def queued(self):
        """Return the number of messages waiting for the writer thread."""
        return len(self._queue)

    @property
    def closed(self):
        """Tell whether :meth:`close` was called."""
        return self._closed

    @property
    def error(self):
        """Return the exception that stopped the writer, or None."""
        return self._error

    def put(self, channel_id, log_time, publish_time, data):
        """Queue one serialized message; return False (dropped) once writing failed."""
        if self._error is not None:
            return False
        if self._closed:
            raise RuntimeError(f'McapSink for {self.path} is closed')
        self._queue.append((channel_id, log_time, publish_time, data))
        if len(self._queue) >= self._max_queue:
            self._wake.set()
            with self._room:
                while len(self._queue) >= self._max_queue and self._error is None:
                    self._room.wait(0.1)
        return True

    def add_metadata(self, name, values):
        """Write a metadata record (str -> str), e.g. 'dlc_ros' lap timing."""
        with self._lock:
            self._writer.add_metadata(name, {str(k): str(v) for k, v in values.items()})

    def _write(self, item):
        channel_id, log_time, publish_time, data = item
        with self._lock:
            self._writer.add_message(channel_id=channel_id, log_time=log_time, data=data,
                                     publish_time=publish_time)
            topic = self._channels[channel_id]
            self.written[topic] += 1

    def _run(self):
        next_flush = time.monotonic() + self._flush_period
        queue = self._queue
        try:
            while True:
                self._wake.wait(max(0.0, min(self._batch_period,
                                             next_flush - time.monotonic())))
                self._wake.clear()
                while queue:
                    item = queue.popleft()
                    if item is _STOP:
                        return
                    self._write(item)
                with self._room:
                    self._room.notify_all()
                if time.monotonic() >= next_flush:
                    with self._lock:
                        self._writer.flush()
                    next_flush = time.monotonic() + self._flush_period
        except Exception as exc:  # noqa: BLE001 - reported by error, on_error and close()
            self._error = exc
            self._drain()
            if self._on_error is not None:
                self._on_error(exc)

    def _drain(self):
        """Empty the queue after a failure (no put() blocks on a full queue)."""
        self._queue.clear()
        with self._room:
            self._room.notify_all()

    def close(self):
        """Write every queued message, the summary and statistics; return counts per topic."""
        if self._closed:
            return dict(self.written)
        self._closed = True
        if self._error is None:
            self._queue.append(_STOP)
            self._wake.set()
        self._thread.join()
        with self._lock:
            if self._error is None:
                self._writer.finish()
            try:
                self._file.close()
            except OSError:  # the buffered rest cannot be written either: left out
                pass
        if self._error is not None:
            raise RuntimeError(f'writing {self.path} failed: {self._error}') from self._error
        return dict(self.written)
