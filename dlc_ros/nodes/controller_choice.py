"""
The controller the ``dlc_controller`` node hosts, chosen by ``controller_type``.

Any controller of :mod:`dlc_ros.core.registry` (the paper's ``deep`` and
the issue-8 baselines).  The node supplies what the registration says the
controller needs, never by its name:

- ``true_jacobian`` (evaluation only): the latest ``/sim/jacobian`` message
  (3 x len(joint_names) row-major, in the order of ``joint_names``), of
  which the columns of the controlled joints are kept (:class:`SimJacobian`);
  until one arrives the node commands zero velocity (WARN).  No other
  controller subscribes it.
- ``kinematic_structure``: the DH table of the ``robot`` description
  (dlc_ros.robots), the joints not controlled held at that robot's home
  angles, so the controlled joints must be its leading joints.
- ``initial_jacobian``: the Jacobian of the deep network (``weights_file``,
  or the seeded random initialisation if empty) at the first joint angles
  stepped, so the estimator starts where the pre-trained controller would;
  the first /sim/jacobian would leak the ground truth into a controller that
  must not see it.

A controller with the ``weights_file`` capability loads ``weights_file``.
"""

import numpy as np

from dlc_ros import robots
from dlc_ros.contract import TASK_DIM
from dlc_ros.core import registry
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.pipeline import WEIGHTS_FILE


class SimJacobian:
    """
    The latest ground-truth Jacobian (p, m) of the controlled joints.

    ``columns``: index of each controlled joint in the joint order of the
    /sim/jacobian message (p x num_joints, row-major).
    """

    def __init__(self, columns, num_joints, task_dim=3):
        """Start with no Jacobian (:attr:`ready` False)."""
        self.columns = list(columns)
        self.shape = (task_dim, num_joints)
        self.J = np.zeros((task_dim, len(self.columns)))
        self.ready = False

    def update(self, data):
        """Store a message's data; return '' or the reason it was refused."""
        arr = np.asarray(data, dtype=float)
        if arr.size != self.shape[0] * self.shape[1]:
            return (f'/sim/jacobian has {arr.size} values, expected '
                    f'{self.shape[0]}x{self.shape[1]} = {self.shape[0] * self.shape[1]}')
        if not np.all(np.isfinite(arr)):
            return '/sim/jacobian contains non-finite values'
        self.J = arr.reshape(self.shape)[:, self.columns].copy()
        self.ready = True
        return ''

    def __call__(self, q):
        """Return the stored Jacobian (p, m); q is ignored (the simulator's own state)."""
        return self.J


def build_controller(kind, config, joints, controlled, weights_file='', robot='ur5e',
                     pose_noise_std=0.0):
    """
    Return (core, sim_jacobian or None, seed network or None) for ``kind``.

    ``joints``: every joint of the command (and /sim/jacobian) in order;
    ``controlled``: the m joints driven (names in ``joints``); ``robot``:
    the description giving the kinematic structure; ``pose_noise_std`` (m):
    the pose sensor's noise, for the controllers that need it (POSE_NOISE).
    The seed network (need
    initial_jacobian) gives the initial estimate at the first joint state
    (:func:`seed_estimate`).  Raises ValueError when the controller cannot
    run with these settings.
    """
    info = registry.info(kind)
    m = len(controlled)
    supplies, source, seed = {}, None, None
    if registry.TRUE_JACOBIAN in info.needs:
        source = SimJacobian([list(joints).index(j) for j in controlled], len(joints))
        supplies['jacobian_fn'] = source
    if registry.KINEMATIC_STRUCTURE in info.needs:
        arm = robots.get(robot)
        if list(controlled) != list(arm.joint_names[:m]):
            raise ValueError(f'{kind} needs the leading {robot} joints as controlled_joints '
                             f'(its structure holds the others fixed), got {list(controlled)}')
        supplies.update(dh_table=arm.dh, fixed_angles=arm.home[m:])
    if registry.POSE_NOISE in info.needs:
        supplies['measurement_noise'] = float(pose_noise_std)
    if registry.INITIAL_JACOBIAN in info.needs:
        seed = DeepJacobianController(config, m, TASK_DIM, weights_file=weights_file or None)
        supplies['initial_jacobian'] = np.zeros((3, m))
    core = info.factory(config, m, TASK_DIM, **supplies)
    if weights_file and WEIGHTS_FILE in core.capabilities:
        core.load(weights_file)
    return core, source, seed


def seed_estimate(core, seed, q):
    """Start a controller that needs an initial Jacobian at the seed network's at q (m,)."""
    core.start_from_jacobian(seed.jacobian(q))
