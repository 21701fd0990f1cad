"""
Real messages of the contract's types for the recording tests.

:func:`sample_messages` builds distinct (index-dependent) messages of JointState,
PoseStamped, Float64MultiArray (labelled) and MultiDOFJointTrajectory;
:func:`values` turns a message (rclpy, mcap-ros2 or rosbags object, they
share field names) into plain nested Python values for comparison.
"""

import array
import os

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import PoseStamped, Transform, Twist
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = {'PYTHONPATH': REPO + os.pathsep + os.environ.get('PYTHONPATH', '')}

TOPICS = {
    '/joint_states': (JointState, 'sensor_msgs/msg/JointState'),
    '/tcp_pose_broadcaster/pose': (PoseStamped, 'geometry_msgs/msg/PoseStamped'),
    '/dlc_controller/learning_state': (Float64MultiArray, 'std_msgs/msg/Float64MultiArray'),
    '/dlc_controller/trajectory': (MultiDOFJointTrajectory,
                                   'trajectory_msgs/msg/MultiDOFJointTrajectory'),
}


def _stamp(msg, i):
    msg.header.stamp.sec = 1000 + i
    msg.header.stamp.nanosec = 1000 * i + 7
    msg.header.frame_id = 'base'


def sample_messages(topic, i):
    """Return message number ``i`` for ``topic`` (values depend on i)."""
    if topic == '/joint_states':
        msg = JointState()
        _stamp(msg, i)
        msg.name = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint']
        msg.position = [0.1 * i, -0.2 * i, 0.3 + i]
        msg.velocity = [float(i), 2.0, -3.5]
        return msg
    if topic == '/tcp_pose_broadcaster/pose':
        msg = PoseStamped()
        _stamp(msg, i)
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = 0.25, -0.5 * i, 0.5
        msg.pose.orientation.w = 1.0
        return msg
    if topic == '/dlc_controller/learning_state':
        msg = Float64MultiArray()
        msg.layout.dim = [MultiArrayDimension(label=lb, size=1, stride=1)
                          for lb in ('kp', 'damped')]
        msg.data = [10.0 + i, float(i % 2)]
        return msg
    msg = MultiDOFJointTrajectory()
    _stamp(msg, i)
    msg.joint_names = ['tool0']
    for k in range(2):
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y, tf.translation.z = -0.5 + 0.01 * k, -0.3, i * 0.1
        tf.rotation.w = 1.0
        tw = Twist()
        tw.linear.x = 0.5 * k
        point.transforms = [tf]
        point.velocities = [tw]
        point.time_from_start = Duration(sec=k + 1, nanosec=i)
        msg.points.append(point)
    return msg


def values(msg):
    """Turn a message object of any of the three libraries into plain values."""
    if isinstance(msg, (str, bytes, bool, int, float)):
        return msg
    if isinstance(msg, np.generic):  # rosbags numpy scalars
        return msg.item()
    if isinstance(msg, (list, tuple, np.ndarray, array.array)):
        return [values(v) for v in msg]
    names = getattr(msg, '__slots__', None) or list(getattr(msg, '__dataclass_fields__', {}))
    if not names:  # mcap-ros2 dynamic messages
        names = list(vars(msg))
    out = {}
    for name in names:
        key = name[1:] if name.startswith('_') and not name.startswith('__') else name
        if key == 'check_fields' or key.startswith('_'):
            continue
        out[key] = values(getattr(msg, key))
    return out
