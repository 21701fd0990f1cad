"""
Message <-> numpy conversions used by the dlc_ros nodes (DESIGN.md section 2).

Nothing here keeps state or publishes: each function maps one message to
arrays or back, so the nodes stay thin and the mapping is unit-testable.
"""

from dataclasses import dataclass

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PointStamped, Transform, Twist, Vector3Stamped
import numpy as np
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint


def stamp_to_sec(stamp):
    """Return a ``builtin_interfaces/Time`` or ``Duration`` as float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_duration(t):
    """Return float seconds ``t`` >= 0 as ``builtin_interfaces/Duration``."""
    ns = int(round(t * 1e9))
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def sec_to_time(t):
    """Return float seconds ``t`` >= 0 as ``builtin_interfaces/Time``."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def joint_indices(names, wanted):
    """
    Map ``wanted`` joint names to their indices in ``names``.

    Returns (indices list, missing names list); extra names are ignored.
    """
    lookup = {n: i for i, n in enumerate(names)}
    missing = [w for w in wanted if w not in lookup]
    return [lookup.get(w, -1) for w in wanted], missing


def joint_state_arrays(msg, wanted):
    """
    Extract (q (m,), qdot (m,)) for the ``wanted`` joints of a JointState.

    Returns ``(q, qdot, '')`` or ``(None, None, reason)`` when a joint is
    missing or the position/velocity arrays do not match the names.
    Non-finite values are returned as they are (the caller decides).
    """
    n = len(msg.name)
    if len(msg.position) != n or len(msg.velocity) != n:
        return None, None, (f'joint state has {n} names, {len(msg.position)} positions and '
                            f'{len(msg.velocity)} velocities (need equal, velocities required)')
    idx, missing = joint_indices(msg.name, wanted)
    if missing:
        return None, None, f'joint state lacks controlled joints {missing}'
    pos = np.asarray(msg.position, dtype=float)
    vel = np.asarray(msg.velocity, dtype=float)
    return pos[idx], vel[idx], ''


class JointSelector:
    """
    :func:`joint_state_arrays` on (names, position, velocity), the name lookup cached.

    A driver sends the same names in every message, so the indices of the
    ``wanted`` joints are looked up only when the names change.
    """

    def __init__(self, wanted):
        self.wanted = list(wanted)
        self._names = None
        self._idx = None
        self._missing = None

    def select(self, names, position, velocity):
        """Return (q (m,), qdot (m,), '') or (None, None, reason), as joint_state_arrays."""
        n = len(names)
        if len(position) != n or len(velocity) != n:
            return None, None, (f'joint state has {n} names, {len(position)} positions and '
                                f'{len(velocity)} velocities (need equal, velocities '
                                'required)')
        if names != self._names:  # a copy: a caller may refill its list in place
            self._idx, self._missing = joint_indices(names, self.wanted)
            self._names = list(names)
        if self._missing:
            return None, None, f'joint state lacks controlled joints {self._missing}'
        pos = np.asarray(position, dtype=float)
        vel = np.asarray(velocity, dtype=float)
        return pos[self._idx], vel[self._idx], ''


def pose_position(msg):
    """Return the position (3,) of a PoseStamped."""
    p = msg.pose.position
    return np.array([p.x, p.y, p.z])


def point_stamped(stamp, frame_id, xyz):
    """Return a PointStamped at ``xyz`` (3,)."""
    msg = PointStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


def vector3_stamped(stamp, frame_id, xyz):
    """Return a Vector3Stamped holding ``xyz`` (3,)."""
    msg = Vector3Stamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = (float(v) for v in xyz)
    return msg


def labelled_array(labels, values):
    """
    Return a Float64MultiArray whose ``layout.dim`` names each value.

    One ``MultiArrayDimension(label, size=1, stride=1)`` per value, in order,
    so a reader finds field ``k`` as ``data[k]`` labelled ``dim[k].label``.
    """
    values = np.asarray(values, dtype=float).reshape(-1)
    if len(labels) != len(values):
        raise ValueError(f'{len(labels)} labels for {len(values)} values')
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=str(lb), size=1, stride=1) for lb in labels]
    msg.data = values.tolist()
    return msg


@dataclass
class TrajectoryArrays:
    """A MultiDOFJointTrajectory as plain arrays (see ``validate_trajectory``)."""

    joint_names: list
    frame_id: str
    stamp: float
    times: np.ndarray
    positions: np.ndarray
    velocities: object
    transform_counts: list
    velocity_counts: list

    def validation_args(self):
        """Return the keyword arguments of ``validate_trajectory``."""
        return dict(joint_names=self.joint_names, frame_id=self.frame_id, times=self.times,
                    positions=self.positions, velocities=self.velocities,
                    transform_counts=self.transform_counts,
                    velocity_counts=self.velocity_counts)


def trajectory_arrays(msg):
    """
    Convert a MultiDOFJointTrajectory to :class:`TrajectoryArrays`.

    Uses ``transforms[0].translation`` and ``velocities[0].linear`` of each
    point; a point without a transform gets a NaN row (its count says why).
    ``velocities`` is None when no point carries one.  ``stamp`` is
    ``header.stamp`` in seconds (0 means "start now").
    """
    k = len(msg.points)
    times = np.empty(k)
    pos = np.full((k, 3), np.nan)
    vel = np.full((k, 3), np.nan)
    tcounts, vcounts = [], []
    for i, pt in enumerate(msg.points):
        times[i] = stamp_to_sec(pt.time_from_start)
        tcounts.append(len(pt.transforms))
        vcounts.append(len(pt.velocities))
        if pt.transforms:
            tr = pt.transforms[0].translation
            pos[i] = (tr.x, tr.y, tr.z)
        if pt.velocities:
            lin = pt.velocities[0].linear
            vel[i] = (lin.x, lin.y, lin.z)
    has_vel = any(vcounts)
    return TrajectoryArrays(list(msg.joint_names), msg.header.frame_id,
                            stamp_to_sec(msg.header.stamp), times, pos,
                            vel if has_vel else None, tcounts, vcounts)


def trajectory_msg(times, positions, velocities=None, frame_id='base', joint='tool0',
                   stamp=None):
    """
    Build a MultiDOFJointTrajectory from times (K,), positions (K, 3), velocities.

    ``stamp`` (builtin_interfaces/Time) defaults to zero: "start on receipt".
    The rotation of every transform is the identity (only positions are used).
    """
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.joint_names = [joint]
    pos = np.asarray(positions, dtype=float).tolist()
    vel = None if velocities is None else np.asarray(velocities, dtype=float).tolist()
    points = []
    for i, t in enumerate(np.asarray(times, dtype=float).tolist()):
        pt = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = pos[i]
        tf.rotation.w = 1.0
        pt.transforms = [tf]
        if vel is not None:
            tw = Twist()
            tw.linear.x, tw.linear.y, tw.linear.z = vel[i]
            pt.velocities = [tw]
        pt.time_from_start = sec_to_duration(t)
        points.append(pt)
    msg.points = points
    return msg
