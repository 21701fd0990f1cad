"""
CDR (XCDR1, little endian) encoding and decoding of the per-step messages, without rclpy.

rclpy converts a message field by field through Python property setters and
getters (a ``float64[]`` setter checks every element in Python; a
``Float64MultiArray`` with 14 labelled dimensions costs ~35 us to publish),
and a taken message is built by calling the Python constructors of every
nested type (~25 us for a JointState).  The nodes' hot paths instead publish
bytes (``Publisher.publish(bytes)`` sends them as the serialized message)
and subscribe ``raw=True``, with the codecs below.  What goes on the wire is
what rclpy itself sends (tests round-trip every codec through
``rclpy.serialization``), so the topic types and the recordings are
unchanged (docs/interface.md).

Layout rules used (OMG CDR, as Fast CDR writes it): a 4-byte encapsulation
header (``00 01 00 00``: CDR, little endian), then every primitive aligned
to its size counted from the end of that header; a string is a uint32 length
(with the terminating NUL) and the bytes; a sequence is a uint32 count and
the elements, an empty sequence of doubles without alignment padding.

:class:`Template` keeps a message whose layout is fixed (names, frame,
labels) serialized once and patches the stamp and the numbers in place.
"""

import struct

ENCAPSULATION = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')
_MAX_COUNT = 1 << 20  # a count beyond this is a malformed message, not a big one


class CdrError(ValueError):
    """A serialized message that does not decode (truncated or inconsistent)."""


class Writer:
    """Append CDR fields to a buffer and remember the offsets of the variable ones."""

    def __init__(self):
        self.buf = bytearray(ENCAPSULATION)

    def _align(self, n):
        pad = (-(len(self.buf) - 4)) % n
        if pad:
            self.buf += bytes(pad)

    def u32(self, value):
        """Append a uint32; return its offset."""
        self._align(4)
        off = len(self.buf)
        self.buf += _U32.pack(value)
        return off

    def stamp(self, sec=0, nanosec=0):
        """Append a builtin_interfaces/Time; return its offset."""
        self._align(4)
        off = len(self.buf)
        self.buf += _STAMP.pack(sec, nanosec)
        return off

    def string(self, text):
        """Append a string."""
        data = text.encode('utf-8')
        self.u32(len(data) + 1)
        self.buf += data + b'\x00'

    def header(self, frame_id, sec=0, nanosec=0):
        """Append a std_msgs/Header; return the offset of its stamp."""
        off = self.stamp(sec, nanosec)
        self.string(frame_id)
        return off

    def doubles(self, values):
        """Append float64 values (a fixed array or a struct's fields); return their offset."""
        self._align(8)
        off = len(self.buf)
        self.buf += struct.pack(f'<{len(values)}d', *values)
        return off

    def double_seq(self, values):
        """Append a float64[] sequence; return the offset of the first value."""
        self.u32(len(values))
        if not len(values):
            return len(self.buf)
        return self.doubles(values)

    def string_seq(self, texts):
        """Append a string[] sequence."""
        self.u32(len(texts))
        for text in texts:
            self.string(text)

    def dims(self, dims):
        """Append a std_msgs/MultiArrayLayout: dims [(label, size, stride)], data_offset 0."""
        self.u32(len(dims))
        for label, size, stride in dims:
            self.string(label)
            self.u32(size)
            self.u32(stride)
        self.u32(0)

    def bytes(self):
        """Return the message as bytes."""
        return bytes(self.buf)


class Template:
    """
    A serialized message with fixed layout whose stamp and float64 block are patched.

    ``values_offset`` is where ``count`` doubles start; ``stamp_offset`` is
    None for a message without a header.
    """

    def __init__(self, writer, values_offset, count, stamp_offset=None):
        self.buf = writer.buf
        self._stamp = stamp_offset
        self._off = values_offset
        self._values = struct.Struct(f'<{count}d')
        self.count = count

    def fill(self, values, sec=0, nanosec=0):
        """Return the message bytes with ``values`` (``count`` floats) and the stamp."""
        if self._stamp is not None:
            _STAMP.pack_into(self.buf, self._stamp, sec, nanosec)
        self._values.pack_into(self.buf, self._off, *values)
        return bytes(self.buf)


# ---------------------------------------------------------------- encoders
def float64_multi_array(count, dims=()):
    """Return a Template of a Float64MultiArray with ``count`` values and fixed ``dims``."""
    w = Writer()
    w.dims(dims)
    off = w.double_seq([0.0] * count)
    return Template(w, off, count)


def xyz_stamped(frame_id):
    """Return a Template of a PointStamped or Vector3Stamped (same layout): 3 values."""
    w = Writer()
    stamp = w.header(frame_id)
    off = w.doubles((0.0, 0.0, 0.0))
    return Template(w, off, 3, stamp)


def pose_stamped(frame_id):
    """Return a Template of a PoseStamped: 7 values (position xyz, orientation xyzw)."""
    w = Writer()
    stamp = w.header(frame_id)
    off = w.doubles((0.0,) * 7)
    return Template(w, off, 7, stamp)


def clock():
    """Return a Template of a rosgraph_msgs/Clock (patched through the stamp only)."""
    w = Writer()
    stamp = w.stamp()
    return Template(w, len(w.buf), 0, stamp)


class JointStateTemplate:
    """
    A JointState with fixed names and frame; position, velocity (and effort) patched.

    ``fields`` of the n names each: 'position', 'velocity', 'effort' in that
    order (a missing field is an empty sequence).
    """

    def __init__(self, names, frame_id='', fields=('position', 'velocity', 'effort')):
        n = len(names)
        w = Writer()
        self._stamp = w.header(frame_id)
        w.string_seq(list(names))
        self._offsets = []
        for field in ('position', 'velocity', 'effort'):
            if field in fields:
                self._offsets.append(w.double_seq([0.0] * n))
            else:
                w.double_seq([])
        self.buf = w.buf
        self._values = struct.Struct(f'<{n}d')

    def fill(self, sec, nanosec, *arrays):
        """Return the message bytes with the stamp and one array (n,) per field."""
        _STAMP.pack_into(self.buf, self._stamp, sec, nanosec)
        for off, values in zip(self._offsets, arrays):
            self._values.pack_into(self.buf, off, *values)
        return bytes(self.buf)


# ---------------------------------------------------------------- decoders
class Reader:
    """Read CDR fields in order from a serialized message (raises CdrError)."""

    def __init__(self, data):
        if len(data) < 4 or data[1] != 1:
            raise CdrError('not a little-endian CDR message (encapsulation '
                           f'{bytes(data[:4]).hex()})')
        self.data = data
        self.pos = 4

    def _align(self, n):
        self.pos += (-(self.pos - 4)) % n

    def u32(self):
        """Read a uint32."""
        self._align(4)
        try:
            (value,) = _U32.unpack_from(self.data, self.pos)
        except struct.error:
            raise CdrError('message truncated') from None
        self.pos += 4
        return value

    def count(self):
        """Read a sequence length (refused when beyond what the message can hold)."""
        n = self.u32()
        if n > _MAX_COUNT or n > len(self.data):
            raise CdrError(f'sequence length {n} beyond the message size {len(self.data)}')
        return n

    def stamp(self):
        """Read a builtin_interfaces/Time as (sec, nanosec)."""
        self._align(4)
        try:
            value = _STAMP.unpack_from(self.data, self.pos)
        except struct.error:
            raise CdrError('message truncated') from None
        self.pos += 8
        return value

    def raw_string(self):
        """Read a string and return its bytes (without the NUL)."""
        n = self.u32()
        end = self.pos + n
        if n == 0 or end > len(self.data):
            raise CdrError('string beyond the end of the message')
        text = bytes(self.data[self.pos:end - 1])
        self.pos = end
        return text

    def string(self):
        """Read a UTF-8 text (an invalid byte is replaced)."""
        return self.raw_string().decode('utf-8', errors='replace')

    def doubles(self, n):
        """Read n float64 values (a tuple)."""
        if n == 0:
            return ()
        self._align(8)
        try:
            values = struct.unpack_from(f'<{n}d', self.data, self.pos)
        except struct.error:
            raise CdrError('message truncated') from None
        self.pos += 8 * n
        return values

    def double_seq(self):
        """Read a float64[] sequence (a tuple)."""
        return self.doubles(self.count())

    def strings_block(self):
        """
        Read a string[] sequence; return (the raw bytes it spans, list of str).

        The raw bytes let a caller that sees the same names every message
        skip decoding them (:class:`JointStateDecoder`).
        """
        start = self.pos
        n = self.count()
        texts = [self.string() for _ in range(n)]
        return bytes(self.data[start:self.pos]), texts


def header(reader):
    """Read a std_msgs/Header: ((sec, nanosec), frame_id)."""
    return reader.stamp(), reader.string()


class JointStateDecoder:
    """
    Decode sensor_msgs/JointState messages; the names are decoded once while they repeat.

    :meth:`decode` returns (sec, nanosec, frame_id, names, position,
    velocity, effort), the arrays as tuples of floats.  A message laid out
    like the last one (same size, same bytes from the frame to the names'
    end, same three counts: a driver's or the simulator's every message) is
    read at the offsets found then, without walking its fields.
    """

    def __init__(self):
        self._names_raw = None
        self._names = []
        self._layout = None  # (size, prefix end, prefix, frame, [(count at, count bytes,
        #                      values at, Struct or None)] of the last message decoded

    def decode(self, data):
        """Decode one serialized JointState (raises CdrError)."""
        layout = self._layout
        if layout is not None and len(data) == layout[0] and data[1] == 1 \
                and data[12:layout[1]] == layout[2]:
            arrays = []
            for at, count, values_at, values in layout[4]:
                if data[at:at + 4] != count:
                    break
                arrays.append(values.unpack_from(data, values_at) if values else ())
            else:
                sec, nanosec = _STAMP.unpack_from(data, 4)
                return (sec, nanosec, layout[3], self._names, *arrays)
        return self._decode(data)

    def _decode(self, data):
        self._layout = None  # until this message is read to its end
        r = Reader(data)
        (sec, nanosec), frame = header(r)
        r._align(4)
        raw = self._names_raw
        if raw is not None and data[r.pos:r.pos + len(raw)] == raw:
            r.pos += len(raw)  # the same names as the last message (padding included)
        else:
            self._names_raw, self._names = r.strings_block()
        prefix_end = r.pos
        arrays, seqs = [], []
        for _ in range(3):
            r._align(4)
            at = r.pos
            n = r.count()
            r._align(8 if n else 1)
            values_at = r.pos
            arrays.append(r.doubles(n))
            seqs.append((at, bytes(data[at:at + 4]), values_at,
                         struct.Struct(f'<{n}d') if n else None))
        if r.pos == len(data) and len(data) >= 12:
            self._layout = (len(data), prefix_end, bytes(data[12:prefix_end]), frame, seqs)
        return (sec, nanosec, frame, self._names, *arrays)


_POSE = struct.Struct('<7d')
_pose_layout = {}  # message size -> (frame bytes from offset 12, frame, values offset)


def pose_stamped_values(data):
    """Decode a PoseStamped: ((sec, nanosec), frame_id, (px, py, pz, qx, qy, qz, qw))."""
    layout = _pose_layout.get(len(data))
    if layout is not None and data[1] == 1 and data[12:12 + len(layout[0])] == layout[0]:
        return _STAMP.unpack_from(data, 4), layout[1], _POSE.unpack_from(data, layout[2])
    r = Reader(data)
    stamp, frame = header(r)
    r._align(8)
    at = r.pos
    values = r.doubles(7)
    if r.pos == len(data) and len(_pose_layout) < 8:  # one layout per frame seen (a few)
        _pose_layout[len(data)] = (bytes(data[12:at]), frame, at)
    return stamp, frame, values


_NO_DIMS = bytes(4)
_plain_arrays = {}  # message size -> (count bytes, Struct) of a layout-free array


def float64_multi_array_values(data):
    """Decode a Float64MultiArray's data (the layout is read past): a tuple of floats."""
    plain = _plain_arrays.get(len(data))
    if plain is not None and data[4:8] == _NO_DIMS and data[12:16] == plain[0] \
            and data[:2] == ENCAPSULATION[:2]:
        return plain[1].unpack_from(data, plain[2])
    values = _float64_multi_array_values(data)
    # no dimensions, data_offset, count, the values (a command): remember where they are
    if data[4:8] == _NO_DIMS and values and len(data) == 20 + 8 * len(values) \
            and len(_plain_arrays) < 8:
        _plain_arrays[len(data)] = (bytes(data[12:16]), struct.Struct(f'<{len(values)}d'), 20)
    return values


def _float64_multi_array_values(data):
    r = Reader(data)
    for _ in range(r.count()):
        r.raw_string()
        r.u32()
        r.u32()
    r.u32()  # data_offset
    return r.double_seq()
