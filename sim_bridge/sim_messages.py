"""
ROS messages of the ``sim`` node (DESIGN.md section 2).

The per-period messages (joint state, pose, /clock, /sim/jacobian) have a
fixed layout (names, frame, dimensions): :class:`StateMessages` serializes
each once and patches the stamp and the numbers in place every period
(dlc_ros.ros.cdr), and the node publishes the bytes, which is what rclpy
would send, without its per-field conversion.  Commands are decoded from
the raw subscription the same way.  Stamps are integer nanoseconds of
simulated time, so they are exact.
"""

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from dlc_ros.ros import cdr
from dlc_ros.ros.diagnostics import LEVELS

BASE_FRAME = 'base'


def stamp(nanoseconds):
    """Return a builtin_interfaces/Time for a non-negative time in ns."""
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def split_ns(nanoseconds):
    """Return (sec, nanosec) of a non-negative time in ns."""
    return divmod(int(nanoseconds), 1_000_000_000)


class StateMessages:
    """The serialized per-period messages of an arm with ``joint_names`` (n joints)."""

    def __init__(self, joint_names, jacobian_rows=3):
        n = len(joint_names)
        self.joint_state = cdr.JointStateTemplate(list(joint_names))
        self.pose = cdr.pose_stamped(BASE_FRAME)
        self.clock = cdr.clock()
        # 3 x n row-major, labelled 'rows' and 'cols' (docs/interface.md)
        self.jacobian = cdr.float64_multi_array(
            jacobian_rows * n, [('rows', jacobian_rows, jacobian_rows * n), ('cols', n, n)])

    def fill_joint_state(self, t_ns, q, qdot, effort):
        """Return the JointState at t (ns) with q, qdot, effort (n,)."""
        sec, nsec = split_ns(t_ns)
        return self.joint_state.fill(sec, nsec, q.tolist(), qdot.tolist(), effort.tolist())

    def fill_pose(self, t_ns, position, quat_xyzw):
        """Return the PoseStamped at t (ns): position (3,) m, quaternion (x, y, z, w)."""
        sec, nsec = split_ns(t_ns)
        return self.pose.fill((*_floats(position), *_floats(quat_xyzw)), sec, nsec)

    def fill_clock(self, t_ns):
        """Return the rosgraph_msgs/Clock at t (ns)."""
        sec, nsec = split_ns(t_ns)
        return self.clock.fill((), sec, nsec)

    def fill_jacobian(self, jac):
        """Return the Float64MultiArray of the p x n Jacobian ``jac`` (row-major)."""
        return self.jacobian.fill(jac.ravel().tolist())


def _floats(values):
    """Return values as Python floats (an array's tolist: struct packs them faster)."""
    return values.tolist() if hasattr(values, 'tolist') else values


def parse_command(data, size):
    """
    Return (command list or None, reason) for a serialized Float64MultiArray command.

    Mirrors forward_command_controller: the wrong number of values or any
    non-finite value rejects the whole message.
    """
    try:
        values = cdr.float64_multi_array_values(data)
    except cdr.CdrError as exc:
        return None, f'malformed message: {exc}'
    if len(values) != size:
        return None, f'expected {size} joint velocities, got {len(values)}'
    for i, v in enumerate(values):
        if not math.isfinite(v):
            return None, f'non-finite value {v} at index {i}'
    return list(values), ''


def diagnostics(t, name, code, message, values, hardware_id):
    """Return a DiagnosticArray with one status (a contract Status code); values: str -> object."""
    level = code.level
    status = DiagnosticStatus(level=LEVELS[level], name=name, message=message,
                              hardware_id=hardware_id)
    values = dict(status_code=code.name, **values)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    out = DiagnosticArray()
    out.header.stamp = t
    out.status = [status]
    return out
