"""
visualization_msgs/MarkerArray serialized directly (CDR), without rclpy's message conversion.

A MarkerArray built from rclpy messages costs the simulator ~0.7 ms to
build (a Python object per Point) and rclpy another 0.7-0.9 ms to convert
when it is published (docs/realtime.md), at 30 Hz of simulated time: about
90 us per lockstep step whenever a viewer or a recorder reads
``/sim/markers``.  :class:`MarkerArrayWriter` appends each marker's fields
to one buffer (dlc_ros.ros.cdr.Writer), the points as one block of
doubles, and the node publishes the bytes: what rclpy would send for the
same MarkerArray (test/test_markers.py compares them byte for byte with
``rclpy.serialization.serialize_message``), so the topic type is unchanged.

Only what the package draws is written: every field a builder of
dlc_ros.ros.markers sets (frame ``base``, ns, id, type, action, pose,
scale, colour, points); the others are their defaults (lifetime 0, not
frame locked, no per-point colours, texture, UV coordinates, text or mesh).
"""

import struct

import numpy as np

from dlc_ros.ros import markers as mk
from dlc_ros.ros.cdr import Writer

ADD = mk.Marker.ADD
DELETE = mk.Marker.DELETE
_U32 = struct.Struct('<I')
_IDS = struct.Struct('<iii')             # id, type, action
_COLOUR_LIFETIME = struct.Struct('<4fiI?')  # ColorRGBA, Duration, frame_locked
_IDENTITY = (0.0, 0.0, 0.0, 1.0)


def _tail():
    """
    Return the fields after ``points``, all at their defaults, serialized.

    They start 4-aligned in every marker (after the points' doubles or an
    empty sequence's count) and hold nothing wider than 4 bytes, so their
    bytes are the same in every marker: written once.
    """
    w = Writer()
    w.u32(0)                    # colors
    w.string('')                # texture_resource
    w.header('', 0, 0)          # texture: CompressedImage header, format, data
    w.string('')
    w.u32(0)
    w.u32(0)                    # uv_coordinates
    w.string('')                # text
    w.string('')                # mesh_resource
    w.string('')                # mesh_file: filename, data
    w.u32(0)
    w.buf += b'\x00'            # mesh_use_embedded_materials
    return bytes(w.buf[4:])


_TAIL = _tail()


class MarkerArrayWriter:
    """Append markers to one serialized MarkerArray; :meth:`bytes` returns it."""

    def __init__(self):
        self._w = Writer()
        self._count_at = self._w.u32(0)
        self.count = 0

    def add(self, ns, kind, stamp, scale=(1.0, 1.0, 1.0), position=(0.0, 0.0, 0.0),
            orientation=_IDENTITY, points=None, colour=None, action=ADD, marker_id=0):
        """
        Append one Marker in frame ``base`` (as dlc_ros.ros.markers.marker builds it).

        ``stamp`` (sec, nanosec); ``points`` (N, 3) m or None; ``colour`` a
        name of markers.COLOURS (default ``ns``).
        """
        w = self._w
        w.header(mk.FRAME, *stamp)
        w.string(ns)
        w._align(4)
        w.buf += _IDS.pack(marker_id, kind, action)
        # pose (position, orientation) and scale: ten doubles in a row
        w.doubles((*(float(v) for v in position), *(float(v) for v in orientation),
                   *(float(v) for v in scale)))
        w._align(4)
        w.buf += _COLOUR_LIFETIME.pack(*mk.COLOURS[colour or ns], 0, 0, False)
        pts = () if points is None else np.asarray(points, dtype='<f8').reshape(-1, 3)
        w.u32(len(pts))
        if len(pts):
            w._align(8)
            w.buf += np.ascontiguousarray(pts).tobytes()
        w.buf += _TAIL              # colors ... mesh_use_embedded_materials: defaults
        self.count += 1

    def ellipsoid(self, ns, stamp, centre, jacobian, scale=mk.ELLIPSOID_SCALE):
        """Append the ellipsoid of ``jacobian`` at ``centre`` (markers.ellipsoid, as bytes)."""
        axes = mk.ellipsoid_axes(jacobian, scale)
        if axes is None or not np.all(np.isfinite(centre)):
            self.add(ns, mk.Marker.SPHERE, stamp, action=DELETE)
            return
        diameters, quat = axes
        self.add(ns, mk.Marker.SPHERE, stamp, scale=diameters.tolist(), position=centre,
                 orientation=quat)

    def bytes(self):
        """Return the serialized MarkerArray."""
        _U32.pack_into(self._w.buf, self._count_at, self.count)
        return self._w.bytes()


def stamp_of(msg_stamp):
    """Return (sec, nanosec) of a builtin_interfaces/Time (None: zero)."""
    if msg_stamp is None:
        return 0, 0
    return msg_stamp.sec, msg_stamp.nanosec
