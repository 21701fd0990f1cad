"""
visualization_msgs/MarkerArray builders for Foxglove and RViz (frame ``base``).

Message construction only (no rclpy): the simulator draws the arm, the tool
trail and the true Jacobian's ellipsoid on ``/sim/markers``; the controller
draws the desired path, the desired point and the learned Jacobian's
ellipsoid on ``/dlc_controller/markers`` (docs/interface.md).  Both
ellipsoids use :func:`ellipsoid_axes` with the same scale, so they compare
directly: the set ``{ELLIPSOID_SCALE * J u : |u| <= 1}``, the tool
displacement in ELLIPSOID_SCALE seconds at unit joint speed (eq1: xdot = J qdot).
"""

import math

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point
import numpy as np
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

FRAME = 'base'
#: marker publication rate, Hz of the publisher's clock (sim time in the package)
MARKER_RATE = 30.0
#: seconds of unit joint speed the ellipsoids show (m per m/s of tool speed)
ELLIPSOID_SCALE = 0.1
#: thinnest ellipsoid axis drawn (m): a singular J still shows as a flat disc
MIN_AXIS = 1e-4

COLOURS = {
    'arm': (0.55, 0.57, 0.60, 1.0),
    'joints': (0.20, 0.22, 0.25, 1.0),
    'tool': (0.10, 0.70, 0.20, 1.0),
    'trail': (0.10, 0.70, 0.20, 0.9),
    'jacobian_true': (0.15, 0.40, 0.95, 0.35),
    'jacobian_learned': (0.95, 0.25, 0.15, 0.35),
    'desired': (1.00, 0.60, 0.00, 1.0),
    'desired_path': (1.00, 0.60, 0.00, 0.8),
}


def quaternion_from_matrix(rot):
    """Return the unit quaternion (x, y, z, w) of a 3x3 rotation matrix."""
    m = np.asarray(rot, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4)
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-300))
        v = [0.0, 0.0, 0.0]
        v[i] = s / 4.0
        v[j] = (m[j, i] + m[i, j]) / s
        v[k] = (m[k, i] + m[i, k]) / s
        q = (v[0], v[1], v[2], (m[k, j] - m[j, k]) / s)
    norm = math.sqrt(sum(c * c for c in q))
    return tuple(c / norm for c in q)


def ellipsoid_axes(jacobian, scale=ELLIPSOID_SCALE):
    """
    Return (diameters (3,), quaternion xyzw) of ``{scale J u : |u| <= 1}``, J (3, m).

    With J = U S V^T the set is U diag(S) times the unit ball: semi-axes
    scale * S along the columns of U (a right-handed U is used).  None when J
    is not finite.
    """
    J = np.asarray(jacobian, dtype=float)
    if J.ndim != 2 or J.shape[0] != 3 or not np.all(np.isfinite(J)):
        return None
    U, S, _ = np.linalg.svd(J)
    sv = np.zeros(3)
    sv[:min(3, S.size)] = S[:3]
    if np.linalg.det(U) < 0.0:
        U = U.copy()
        U[:, 2] = -U[:, 2]
    diameters = np.maximum(2.0 * scale * sv, MIN_AXIS)
    return diameters, quaternion_from_matrix(U)


def _colour(name):
    r, g, b, a = COLOURS[name]
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(xyz):
    return [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in xyz]


def point(xyz):
    """Return a geometry_msgs/Point at ``xyz`` (3,) m."""
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def marker(ns, kind, stamp, colour=None, scale=(1.0, 1.0, 1.0), marker_id=0):
    """Return a Marker of type ``kind`` in frame ``base`` (ADD, forever, identity pose)."""
    msg = Marker()
    msg.header.frame_id = FRAME
    msg.header.stamp = stamp
    msg.ns, msg.id, msg.type, msg.action = ns, marker_id, kind, Marker.ADD
    msg.pose.orientation.w = 1.0
    msg.scale.x, msg.scale.y, msg.scale.z = (float(s) for s in scale)
    msg.color = _colour(colour or ns)
    msg.lifetime = Duration()
    return msg


def line_strip(ns, stamp, points, width, colour=None):
    """Return a LINE_STRIP through ``points`` (N, 3) m, ``width`` m."""
    msg = marker(ns, Marker.LINE_STRIP, stamp, colour, (width, 0.0, 0.0))
    msg.points = _points(points)
    return msg


def sphere_list(ns, stamp, points, diameter, colour=None):
    """Return a SPHERE_LIST at ``points`` (N, 3) m."""
    msg = marker(ns, Marker.SPHERE_LIST, stamp, colour, (diameter,) * 3)
    msg.points = _points(points)
    return msg


def sphere(ns, stamp, centre, diameter, colour=None):
    """Return a SPHERE of ``diameter`` m at ``centre`` (3,)."""
    msg = marker(ns, Marker.SPHERE, stamp, colour, (diameter,) * 3)
    _place(msg, centre)
    return msg


def ellipsoid(ns, stamp, centre, jacobian, scale=ELLIPSOID_SCALE):
    """Return the ellipsoid of ``jacobian`` (3, m) at ``centre``; DELETE if J is not finite."""
    axes = ellipsoid_axes(jacobian, scale)
    msg = marker(ns, Marker.SPHERE, stamp)
    if axes is None or not np.all(np.isfinite(centre)):
        msg.action = Marker.DELETE
        return msg
    diameters, quat = axes
    msg.scale.x, msg.scale.y, msg.scale.z = diameters.tolist()
    _place(msg, centre)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quat
    return msg


def delete(ns, stamp, marker_id=0):
    """Return a DELETE of marker ``ns``/``marker_id``."""
    msg = marker(ns, Marker.SPHERE, stamp)
    msg.id, msg.action = marker_id, Marker.DELETE
    return msg


def _place(msg, centre):
    p = msg.pose.position
    p.x, p.y, p.z = (float(v) for v in centre)


def decimate(points, most):
    """Return at most ``most`` rows of ``points`` (N, 3), evenly spaced, the last kept."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(pts) <= most:
        return pts
    index = np.unique(np.linspace(0, len(pts) - 1, most).round().astype(int))
    return pts[index]


def array(markers):
    """Return a MarkerArray of ``markers``."""
    msg = MarkerArray()
    msg.markers = list(markers)
    return msg


class RateGate:
    """Let publications through at ``rate`` on average, on a given clock (ns), no drift."""

    def __init__(self, rate=MARKER_RATE):
        self.period_ns = int(round(1e9 / rate)) if rate > 0.0 else None
        self._next = None

    def due(self, t_ns):
        """Return whether to publish at time ``t_ns``; a clock going back restarts."""
        if self.period_ns is None:
            return False
        if self._next is None or t_ns < self._next - 2 * self.period_ns:
            self._next = t_ns + self.period_ns
            return True
        if t_ns < self._next:
            return False
        # the next slot on the grid after t (late calls skip slots, never bunch up)
        self._next += self.period_ns * ((t_ns - self._next) // self.period_ns + 1)
        return True
