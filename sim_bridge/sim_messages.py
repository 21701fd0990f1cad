"""
ROS message conversion for the ``sim`` node (DESIGN.md section 2).

The node keeps one message object per topic and refills it every period
(cheaper than building new ones at 500 Hz); these helpers do the filling.
Stamps are integer nanoseconds of simulated time, so they are exact.
"""

import array
import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from dlc_ros.ros.diagnostics import LEVELS

BASE_FRAME = 'base'


def stamp(nanoseconds):
    """Return a builtin_interfaces/Time for a non-negative time in ns."""
    sec, nsec = divmod(int(nanoseconds), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def new_joint_state(joint_names):
    """Return a JointState with the names set (the arm's joint order)."""
    msg = JointState()
    msg.name = list(joint_names)
    return msg


def fill_joint_state(msg, t, q, qdot, effort):
    """Fill ``msg`` with time t (Time) and q, qdot, effort (n,)."""
    msg.header.stamp = t
    msg.position = array.array('d', q.tobytes())
    msg.velocity = array.array('d', qdot.tobytes())
    msg.effort = array.array('d', effort.tobytes())
    return msg


def new_pose():
    """Return a PoseStamped in frame ``base``."""
    msg = PoseStamped()
    msg.header.frame_id = BASE_FRAME
    return msg


def fill_pose(msg, t, position, quat_xyzw):
    """Fill ``msg`` with time t, position (3,) m and quaternion (x, y, z, w)."""
    msg.header.stamp = t
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    o.x, o.y, o.z, o.w = (float(v) for v in quat_xyzw)
    return msg


def fill_clock(msg, t):
    """Fill a rosgraph_msgs/Clock with time t."""
    msg.clock = t
    return msg


def new_clock():
    """Return an empty rosgraph_msgs/Clock."""
    return Clock()


def new_jacobian(rows, cols):
    """Return a Float64MultiArray laid out as rows x cols row-major ('rows', 'cols')."""
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label='rows', size=rows, stride=rows * cols),
                      MultiArrayDimension(label='cols', size=cols, stride=cols)]
    return msg


def fill_jacobian(msg, jac):
    """Fill ``msg`` with the p x n Jacobian ``jac`` (row-major)."""
    msg.data = array.array('d', jac.tobytes())
    return msg


def parse_command(msg, size):
    """
    Return (command list or None, reason) for a Float64MultiArray command.

    Mirrors forward_command_controller: the wrong number of values or any
    non-finite value rejects the whole message.
    """
    data = msg.data
    if len(data) != size:
        return None, f'expected {size} joint velocities, got {len(data)}'
    for i, v in enumerate(data):
        if not math.isfinite(v):
            return None, f'non-finite value {v} at index {i}'
    return list(data), ''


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
