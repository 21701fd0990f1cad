"""
UR5e forward kinematics from Universal Robots' published DH parameters.

Standard Denavit-Hartenberg convention, one transform per joint::

    T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)

with the ``base`` frame of the DH table and ``tool0`` at the flange.  Plain
numpy; used to check the MJCF model, as a kinematic plant in tests and as the
known-structure regressor of the adaptive-Jacobian baseline.  The controller
itself never computes forward kinematics (DESIGN.md section 2).
"""

import numpy as np

#: DH parameters of the UR5e (Universal Robots, "DH parameters for
#: calculations of kinematics and dynamics"), metres and radians.
D = np.array([0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996])
A = np.array([0.0, -0.425, -0.3922, 0.0, 0.0, 0.0])
ALPHA = np.array([np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0])

JOINT_NAMES = (
    'shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
    'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint',
)

#: Approximately the paper's home x = [0.2672, -0.5157, 0.5309] m.
HOME_Q = np.array([1.8173, -1.4147, 1.3176, -np.pi / 2, -np.pi / 2, 0.0])


def dh_transform(theta, d, a, alpha):
    """Return the 4x4 transform Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha), np.sin(alpha)
    return np.array([
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0.0, sa, ca, d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def link_frames(q, d=D, a=A, alpha=ALPHA):
    """Return the 7 frames base, 1..6 (tool0) as an array of shape (7, 4, 4)."""
    frames = np.empty((7, 4, 4))
    frames[0] = np.eye(4)
    for i in range(6):
        frames[i + 1] = frames[i] @ dh_transform(q[i], d[i], a[i], alpha[i])
    return frames


def tool0_pose(q, d=D, a=A, alpha=ALPHA):
    """Return the 4x4 pose of tool0 in ``base`` for joint positions q (6,)."""
    return link_frames(np.asarray(q, dtype=float), d, a, alpha)[-1]


def tool0_position(q, d=D, a=A, alpha=ALPHA):
    """Return the tool0 position (3,) in ``base``, metres."""
    return tool0_pose(q, d, a, alpha)[:3, 3]


def position_jacobian(q, d=D, a=A, alpha=ALPHA):
    """
    Return the 3x6 geometric position Jacobian of tool0 in ``base``.

    Column i is ``z_{i-1} x (p_tool - p_{i-1})`` for revolute joint i.
    """
    frames = link_frames(np.asarray(q, dtype=float), d, a, alpha)
    p_tool = frames[-1, :3, 3]
    z = frames[:-1, :3, 2]
    p = frames[:-1, :3, 3]
    return np.cross(z, p_tool - p).T
