"""
UR5e description: Universal Robots' published DH table, joints and limits.

Standard Denavit-Hartenberg convention (:mod:`dlc_ros.robots.dh`) with the
``base`` frame of the DH table and ``tool0`` at the flange.  Used by the
simulator (through :data:`DESCRIPTION`), to check the MJCF model, as a
kinematic plant in tests and as the known structure of the adaptive-Jacobian
baseline.  The controller itself never computes forward kinematics
(DESIGN.md section 2).
"""

import numpy as np

from dlc_ros.robots import dh
from dlc_ros.robots.description import RobotDescription

#: DH parameters of the UR5e (Universal Robots, "DH parameters for
#: calculations of kinematics and dynamics"), metres and radians.
D = np.array([0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996])
A = np.array([0.0, -0.425, -0.3922, 0.0, 0.0, 0.0])
ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])
TABLE = dh.DHTable(D, A, ALPHA)

JOINT_NAMES = (
    'shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
    'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint',
)

#: Approximately the paper's home x = [0.2672, -0.5157, 0.5309] m.
HOME_Q = np.array([1.8173, -1.4147, 1.3176, -np.pi / 2, -np.pi / 2, 0.0])

#: Joint speed limit (rad/s) of every UR5e joint.
VELOCITY_LIMIT = np.pi

#: Joint position limits (rad): +-2 pi, elbow +-pi (ur_description).
POSITION_LIMITS = (2 * np.pi, 2 * np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)


def link_frames(q, d=D, a=A, alpha=ALPHA):
    """Return the 7 frames base, 1..6 (tool0) as an array of shape (7, 4, 4)."""
    return dh.link_frames(np.asarray(q, dtype=float), dh.DHTable(d, a, alpha))


def tool0_pose(q, d=D, a=A, alpha=ALPHA):
    """Return the 4x4 pose of tool0 in ``base`` for joint positions q (6,)."""
    return link_frames(q, d, a, alpha)[-1]


def tool0_position(q, d=D, a=A, alpha=ALPHA):
    """Return the tool0 position (3,) in ``base``, metres."""
    return tool0_pose(q, d, a, alpha)[:3, 3]


def position_jacobian(q, d=D, a=A, alpha=ALPHA):
    """Return the 3x6 geometric position Jacobian of tool0 in ``base``."""
    return dh.position_jacobian(q, dh.DHTable(d, a, alpha))


def build_mjcf(timestep=0.001, gravity=True):
    """Return the UR5e MJCF (:func:`dlc_ros.robots.ur5e_mjcf.build_mjcf`)."""
    # Imported here: the model module reads this module's table.
    from dlc_ros.robots import ur5e_mjcf
    return ur5e_mjcf.build_mjcf(timestep, gravity)


DESCRIPTION = RobotDescription(
    name='ur5e', joint_names=JOINT_NAMES, dh=TABLE,
    lower=-np.array(POSITION_LIMITS), upper=np.array(POSITION_LIMITS),
    velocity_limits=np.full(6, VELOCITY_LIMIT), home=HOME_Q,
    # The paper controls the three major axes; the wrist holds its angles.
    controlled_joints=JOINT_NAMES[:3], build_mjcf=build_mjcf)
