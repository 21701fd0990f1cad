"""
Franka Emika Panda description: 7 revolute joints, published kinematics and limits.

Franka publishes the kinematics in Craig's (modified) DH convention
(frankaemika.github.io, "Robot and interface specifications"):

====== ======== ======== =========
joint  a (m)    d (m)    alpha
====== ======== ======== =========
1      0        0.333    0
2      0        0        -pi/2
3      0        0.316    pi/2
4      0.0825   0        pi/2
5      -0.0825  0.384    -pi/2
6      0        0        pi/2
7      0.088    0        pi/2
flange 0        0.107    0
====== ======== ======== =========

With ``Rx(alpha) Tx(a)`` commuting, the modified chain regroups exactly into
the standard one of :mod:`dlc_ros.robots.dh` (each joint's d with the next
row's a and alpha; the flange's d joins joint 7), which is :data:`TABLE`.
The standard frames differ from Franka's link frames, but the flange
(``tool0``) is the same point and orientation.  Joint position, speed and
torque limits are Franka's data-sheet values; the home pose is Franka's
"ready" pose.
"""

import numpy as np

from dlc_ros.robots import dh
from dlc_ros.robots.description import RobotDescription

#: Standard DH table regrouped from Franka's modified table (see above).
TABLE = dh.DHTable(
    d=np.array([0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.107]),
    a=np.array([0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0]),
    alpha=np.array([-np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2, 0.0]))

#: d of Franka's modified table: link frame i sits at (0, 0, d_i) in MJCF body i.
CRAIG_D = (0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0)

JOINT_NAMES = tuple(f'panda_joint{i}' for i in range(1, 8))

#: Joint position limits (rad), Franka data sheet.
LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
#: Joint speed limits (rad/s), Franka data sheet.
VELOCITY_LIMITS = np.array([2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100])
#: Joint torque limits (N m), Franka data sheet.
TORQUE_LIMITS = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)

#: Franka's "ready" pose (rad); the flange is then about 0.31 m in front of
#: the base at 0.49 m height (tool0_position(HOME_Q)).
HOME_Q = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])

#: Where the paper's lemniscate and initial position are moved for this arm:
#: the paper's points (Section 4, placed for the UR5e's workspace, partly
#: below the base) plus this offset are in front of the Panda, within reach
#: and away from its singularities.
EXPERIMENT_OFFSET = (0.95, 0.3, 0.45)


def build_mjcf(timestep=0.001, gravity=True):
    """Return the Panda MJCF (:func:`dlc_ros.robots.panda_mjcf.build_mjcf`)."""
    # Imported here: the model module reads this module's table.
    from dlc_ros.robots import panda_mjcf
    return panda_mjcf.build_mjcf(timestep, gravity)


DESCRIPTION = RobotDescription(
    name='panda', joint_names=JOINT_NAMES, dh=TABLE, lower=LOWER, upper=UPPER,
    velocity_limits=VELOCITY_LIMITS, home=HOME_Q,
    # Redundant (7 joints, 3-D position): all are controlled, the damped
    # pseudo-inverse picks the least-norm joint velocity.
    controlled_joints=JOINT_NAMES, build_mjcf=build_mjcf,
    experiment_offset=EXPERIMENT_OFFSET)
