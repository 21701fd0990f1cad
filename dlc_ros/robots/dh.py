"""
Standard Denavit-Hartenberg kinematics of a serial arm of revolute joints.

One transform per joint::

    T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)

from the ``base`` frame of the table to the flange (the last frame).  Plain
numpy, shared by every robot description of :mod:`dlc_ros.robots`.
"""

from collections import namedtuple

import numpy as np

#: A standard DH table: arrays (n,) of d (m), a (m) and alpha (rad).
DHTable = namedtuple('DHTable', 'd a alpha')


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


def link_frames(q, table):
    """Return the n + 1 frames base, 1..n (flange), shape (n + 1, 4, 4)."""
    n = len(table.d)
    frames = np.empty((n + 1, 4, 4))
    frames[0] = np.eye(4)
    for i in range(n):
        frames[i + 1] = frames[i] @ dh_transform(q[i], table.d[i], table.a[i],
                                                 table.alpha[i])
    return frames


def position_jacobian(q, table):
    """
    Return the 3 x n geometric position Jacobian of the flange in ``base``.

    Column i is ``z_{i-1} x (p_flange - p_{i-1})`` for revolute joint i.
    """
    frames = link_frames(np.asarray(q, dtype=float), table)
    p_tool = frames[-1, :3, 3]
    z = frames[:-1, :3, 2]
    p = frames[:-1, :3, 3]
    return np.cross(z, p_tool - p).T
