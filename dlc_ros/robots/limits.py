"""
What the controller node takes from the robot description: speed limits and reach.

Plain numpy (no rclpy).  The learning core never sees these numbers; the
node uses them for safety checks only:

* ``speed_limits`` (rad/s per joint): the largest ``max_joint_velocity``
  accepted, and the joint-jump check of :mod:`dlc_ros.nodes.motion_hold`;
* a reach sphere (``reach_centre``, ``reach_radius``, m, frame ``base``):
  a desired point outside it cannot be reached by any joint configuration
  and the trajectory is refused (:mod:`dlc_ros.trajectory.validation`).

The reach radius is derived from the arm's DH table: the largest distance
from the origin of DH frame 1 (the shoulder) to tool0 over 20 000 seeded
random joint configurations within the joint limits, plus 2 % for the
sampling.  It is capped by the triangle-inequality bound (the sum of the
link translations beyond frame 1), which no configuration can exceed.  For
every arm of :mod:`dlc_ros.robots` both are printed by
``python -m dlc_ros.robots.limits``.
"""

from dataclasses import dataclass
import functools

import numpy as np

from dlc_ros import robots

SAMPLES = 20000
MARGIN = 1.02


@dataclass(frozen=True)
class RobotLimits:
    """Joint names, per-joint speed limits (rad/s) and the reach sphere (m)."""

    name: str
    joint_names: tuple
    speed_limits: np.ndarray
    reach_centre: np.ndarray
    reach_radius: float

    def speed_limit(self, joints):
        """Return the speed limits (rad/s) of the named joints."""
        index = {n: i for i, n in enumerate(self.joint_names)}
        return np.array([self.speed_limits[index[j]] for j in joints])


def _dh_batch(q, d, a, alpha):
    """Return the transforms (N, 4, 4) of one DH row for joint angles q (N,)."""
    ct, st = np.cos(q), np.sin(q)
    ca, sa = np.cos(alpha), np.sin(alpha)
    t = np.zeros((len(q), 4, 4))
    t[:, 0, 0], t[:, 0, 1], t[:, 0, 2], t[:, 0, 3] = ct, -st * ca, st * sa, a * ct
    t[:, 1, 0], t[:, 1, 1], t[:, 1, 2], t[:, 1, 3] = st, ct * ca, -ct * sa, a * st
    t[:, 2, 1], t[:, 2, 2], t[:, 2, 3] = sa, ca, d
    t[:, 3, 3] = 1.0
    return t


def reach_sphere(d, a, alpha, lower, upper, samples=SAMPLES, seed=0):
    """
    Return (centre (3,), radius, sampled max, triangle bound) for a DH arm.

    ``d``, ``a``, ``alpha`` (n,) standard DH; ``lower``/``upper`` (n,) joint
    limits, rad.  The centre is the origin of DH frame 1 (it does not depend
    on q_1 when a_1 = 0, as for the UR arms).
    """
    rng = np.random.default_rng(seed)
    n = len(d)
    q = rng.uniform(lower, upper, size=(samples, n))
    frames = np.broadcast_to(np.eye(4), (samples, 4, 4)).copy()
    first = None
    for i in range(n):
        frames = frames @ _dh_batch(q[:, i], d[i], a[i], alpha[i])
        if i == 0:
            first = frames[:, :3, 3].copy()
    dist = np.linalg.norm(frames[:, :3, 3] - first, axis=1)
    sampled = float(dist.max())
    bound = float(sum(np.hypot(d[i], a[i]) for i in range(1, n)))
    centre = first[0] if np.allclose(first, first[0]) else np.array([0.0, 0.0, d[0]])
    return centre, min(sampled * MARGIN, bound), sampled, bound


@functools.lru_cache(maxsize=None)
def limits_of(name=robots.DEFAULT_ROBOT):
    """Return the RobotLimits of the robot description ``name`` (computed once per process)."""
    robot = robots.get(name)
    table = robot.dh
    centre, radius, _, _ = reach_sphere(np.asarray(table.d), np.asarray(table.a),
                                        np.asarray(table.alpha), robot.lower, robot.upper)
    speed = np.asarray(robot.velocity_limits, dtype=float)
    return RobotLimits(robot.name, tuple(robot.joint_names), speed, centre, radius)


if __name__ == '__main__':
    for _name in robots.ROBOTS:
        _robot = robots.get(_name)
        _c, _r, _s, _b = reach_sphere(np.asarray(_robot.dh.d), np.asarray(_robot.dh.a),
                                      np.asarray(_robot.dh.alpha), _robot.lower, _robot.upper)
        print(f'{_name} reach sphere: centre {np.round(_c, 4).tolist()} m, sampled max '
              f'{_s:.4f} m, triangle bound {_b:.4f} m, radius used {_r:.4f} m')
