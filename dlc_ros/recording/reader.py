"""
Read a recording, including one whose writer was killed (no rclpy here).

A finished MCAP ends with a summary and a footer; a file whose recorder was
SIGKILLed does not, and seeking readers (``mcap``'s ``make_reader`` on a
file, ``rosbags``) refuse it.  This reader goes through the file *in order*
with ``mcap``'s non-seeking :class:`~mcap.stream_reader.StreamReader` (chunk
CRCs checked) and stops at the first incomplete record: every message of the
complete chunks before the tail is recovered, i.e. everything up to the
recorder's last periodic flush.  The command line equivalent::

    python -m dlc_ros.recording.reader RUN.mcap

Any file that does not start with the MCAP magic raises :class:`NotMcapError`.
"""

from dataclasses import dataclass, field
import os
import sys

from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

MAGIC = b'\x89MCAP0\r\n'


class NotMcapError(ValueError):
    """The file is missing, empty or not an MCAP file."""


@dataclass
class RawMessage:
    """One recorded message, still serialized."""

    topic: str
    type_name: str
    log_time: int
    publish_time: int
    data: bytes
    channel_id: int


@dataclass
class Recording:
    """What :func:`read_recording` found in a file."""

    path: str
    channels: dict = field(default_factory=dict)  # id -> mcap Channel
    schemas: dict = field(default_factory=dict)  # id -> mcap Schema
    metadata: list = field(default_factory=list)  # [(name, {key: value})] in file order
    messages: list = field(default_factory=list)  # RawMessage, file order
    complete: bool = False  # footer reached: the writer finished the file
    error: str = ''  # why reading stopped early (truncated tail)

    @property
    def recovered(self):
        """Return the number of messages read."""
        return len(self.messages)

    def counts(self):
        """Messages per topic."""
        out = {}
        for msg in self.messages:
            out[msg.topic] = out.get(msg.topic, 0) + 1
        return out

    def metadata_dict(self, name):
        """Merge every metadata record called ``name`` (later records win)."""
        merged = {}
        for rec_name, values in self.metadata:
            if rec_name == name:
                merged.update(values)
        return merged

    def describe(self):
        """One line: complete or truncated, and how many messages were recovered."""
        state = 'complete' if self.complete else f'truncated ({self.error})'
        return f'{self.path}: {state}; {self.recovered} messages recovered'


def check_mcap(path):
    """Raise NotMcapError unless ``path`` is a readable file starting with the MCAP magic."""
    try:
        with open(path, 'rb') as stream:
            head = stream.read(len(MAGIC))
    except OSError as exc:
        raise NotMcapError(f'cannot read {path}: {exc.strerror or exc}') from exc
    if head != MAGIC:
        what = 'is empty' if not head else 'is not an MCAP file (bad magic)'
        raise NotMcapError(f'{path} {what}')


def iter_messages(path, topics=None, progress=None, recording=None):
    """
    Yield the RawMessage records of ``path`` in file order, tolerating a cut tail.

    Only ``topics`` when given.  ``recording`` (a :class:`Recording`) is
    filled with channels, schemas, metadata, ``complete`` and ``error`` as
    the file is read.  ``progress(fraction)`` gets the fraction of bytes
    read (0..1) about every 2 %.
    """
    check_mcap(path)
    wanted = set(topics) if topics else None
    rec = recording if recording is not None else Recording(path=str(path))
    size = max(os.path.getsize(path), 1)
    next_report = 0.0
    with open(path, 'rb') as stream:
        reader = StreamReader(stream, validate_crcs=True)
        try:
            for record in reader.records:
                if isinstance(record, Message):
                    channel = rec.channels.get(record.channel_id)
                    if channel is not None and (wanted is None or channel.topic in wanted):
                        schema = rec.schemas.get(channel.schema_id)
                        yield RawMessage(channel.topic, schema.name if schema else '',
                                         record.log_time, record.publish_time, record.data,
                                         record.channel_id)
                elif isinstance(record, Channel):
                    rec.channels.setdefault(record.id, record)
                elif isinstance(record, Schema):
                    rec.schemas.setdefault(record.id, record)
                elif isinstance(record, Metadata):
                    rec.metadata.append((record.name, dict(record.metadata)))
                elif isinstance(record, Footer):
                    rec.complete = True
                if progress is not None and stream.tell() / size >= next_report:
                    progress(min(stream.tell() / size, 1.0))
                    next_report = stream.tell() / size + 0.02
        except Exception as exc:  # noqa: BLE001 - EndOfFile, CRC or zstd error of a cut tail
            rec.error = f'{type(exc).__name__}: {exc}' if str(exc) else type(exc).__name__
    if progress is not None:
        progress(1.0)


def read_recording(path, topics=None, progress=None):
    """Read ``path`` whole (see :func:`iter_messages`); return a :class:`Recording`."""
    rec = Recording(path=str(path))
    rec.messages = list(iter_messages(path, topics, progress, rec))
    return rec


def main(argv=None):
    """Print what a (possibly truncated) recording holds; exit 1 if it is not MCAP."""
    paths = sys.argv[1:] if argv is None else argv
    status = 0
    for path in paths:
        try:
            rec = read_recording(path)
        except NotMcapError as exc:
            print(f'error: {exc}', file=sys.stderr)
            status = 1
            continue
        print(rec.describe())
        for topic, count in sorted(rec.counts().items()):
            print(f'  {topic}: {count}')
    return status


if __name__ == '__main__':
    raise SystemExit(main())
