"""
:class:`RobotDescription`: what the simulator and the controller know of an arm.

One instance per arm (:mod:`dlc_ros.robots.ur5e`, ...), found by name through
:func:`dlc_ros.robots.get`.  The controller's learning core never reads it;
the nodes and tools use it for joint names, limits and sizes, the simulator
for the MJCF model, and the A2 baseline (known kinematic structure) for its
DH table.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dlc_ros.robots import dh


@dataclass(frozen=True, eq=False)  # array fields: compared by identity
class RobotDescription:
    """
    An arm of revolute joints with a standard DH table and an MJCF builder.

    ``lower``/``upper``: joint position limits (rad); ``velocity_limits``
    (rad/s); ``home``: the rest pose (rad); ``controlled_joints``: the joints
    the learned Jacobian drives by default; ``build_mjcf(timestep, gravity)``
    returns the MuJoCo model (site ``tool0`` at the DH flange);
    ``experiment_offset`` (3,) m: the translation that moves the paper's
    lemniscate and initial position (Section 4, placed for the UR5e) into
    this arm's workspace.
    """

    name: str
    joint_names: tuple
    dh: dh.DHTable
    lower: np.ndarray
    upper: np.ndarray
    velocity_limits: np.ndarray
    home: np.ndarray
    controlled_joints: tuple
    build_mjcf: Callable
    experiment_offset: tuple = (0.0, 0.0, 0.0)

    @property
    def num_joints(self):
        """Return the number of joints n."""
        return len(self.joint_names)

    def controlled_indices(self, names=None):
        """Return the index of each controlled joint (default ones if names is None)."""
        names = self.controlled_joints if names is None else names
        return [self.joint_names.index(n) for n in names]

    def link_frames(self, q):
        """Return the frames base, 1..n (flange), shape (n + 1, 4, 4)."""
        return dh.link_frames(np.asarray(q, dtype=float), self.dh)

    def tool0_pose(self, q):
        """Return the 4x4 pose of tool0 (the DH flange) in ``base``."""
        return self.link_frames(q)[-1]

    def tool0_position(self, q):
        """Return the tool0 position (3,) in ``base``, metres."""
        return self.link_frames(q)[-1, :3, 3]

    def position_jacobian(self, q):
        """Return the 3 x n position Jacobian of tool0 in ``base``."""
        return dh.position_jacobian(q, self.dh)

    def limit_problem(self, q, what='joint positions'):
        """Return why q (n,) is not a valid pose of this arm, or ''."""
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.num_joints,):
            return (f'{what} needs {self.num_joints} values ({self.name} order), '
                    f'got {arr.size}')
        if not np.all(np.isfinite(arr)):
            return f'{what} must be finite'
        bad = np.flatnonzero((arr < self.lower) | (arr > self.upper))
        if bad.size:
            i = int(bad[0])
            return (f'{what}[{i}] ({self.joint_names[i]}) = {arr[i]:.4f} rad outside '
                    f'[{self.lower[i]:.4f}, {self.upper[i]:.4f}]')
        return ''
