"""
The controller the ``dlc_controller`` node hosts, chosen by ``controller_type``.

``deep`` is :class:`dlc_ros.core.controller.DeepJacobianController` (eq1,
eq9-eq261, eq16/eq16a); the other names are the issue-8 baselines of
:func:`dlc_ros.core.baselines.make_baseline`.  This module adds what the node
must supply on top of the core:

- ``known_jacobian`` (A0, evaluation only): the true Jacobian is the latest
  ``/sim/jacobian`` message (3 x len(joint_names) row-major, in the order of
  ``joint_names``), of which the columns of the controlled joints are kept
  (:class:`SimJacobian`); until one
  arrives the node commands zero velocity (WARN).  No other type subscribes it.
- ``broyden`` / ``rls`` (A4): the initial estimate is the Jacobian of the
  deep network (``weights_file``, or the seeded random initialisation if
  empty) at the first joint angles stepped, so the estimator starts where
  the pre-trained controller would; the first /sim/jacobian would leak the
  ground truth into a baseline that must not see it.
- ``adaptive_jacobian`` (A2): the known structure is the DH table of the
  ``robot`` description (dlc_ros.robots), the joints not controlled held at
  that robot's home angles.
- ``frozen_network`` / ``tracking_only`` load ``weights_file``; ``deep`` too.
"""

import numpy as np

from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros import robots
from dlc_ros.ros.controller_params import CONTROLLER_TYPES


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


def build_controller(kind, config, joints, controlled, weights_file='', robot='ur5e'):
    """
    Return (core, sim_jacobian or None, seed network or None) for ``kind``.

    ``joints``: every joint of the command (and /sim/jacobian) in order;
    ``controlled``: the m joints driven (names in ``joints``); ``robot``:
    the description whose structure adaptive_jacobian knows.  The seed
    network (broyden, rls) gives the initial estimate at the first joint
    state (:func:`seed_estimate`).  Raises ValueError when the type cannot
    run with these settings.
    """
    if kind not in CONTROLLER_TYPES:
        raise ValueError(f'controller_type={kind!r} is not one of {list(CONTROLLER_TYPES)}')
    m = len(controlled)
    if kind == 'deep':
        core = DeepJacobianController(config, m, 3)
        if weights_file:
            core.load(weights_file)
        return core, None, None
    if kind in ('frozen_network', 'tracking_only'):
        return make_baseline(kind, config, m, 3, weights_file=weights_file or None), None, None
    if kind == 'known_jacobian':
        source = SimJacobian([list(joints).index(j) for j in controlled], len(joints))
        return make_baseline(kind, config, m, 3, jacobian_fn=source), source, None
    if kind == 'adaptive_jacobian':
        arm = robots.get(robot)
        if list(controlled) != list(arm.joint_names[:m]):
            raise ValueError(f'adaptive_jacobian needs the leading {robot} joints as '
                             f'controlled_joints (its regressor holds the others fixed), '
                             f'got {list(controlled)}')
        return make_baseline(kind, config, m, 3, dh_table=arm.dh,
                             fixed_angles=arm.home[m:]), None, None
    if kind in ('broyden', 'rls'):
        seed = DeepJacobianController(config, m, 3)
        if weights_file:
            seed.load(weights_file)
        core = make_baseline(kind, config, m, 3, initial_jacobian=np.zeros((3, m)))
        return core, None, seed
    return make_baseline(kind, config, m, 3), None, None


def seed_estimate(core, seed, q):
    """Set a secant estimator's Jacobian to the seed network's at q (m,)."""
    core.set_parameters([seed.jacobian(q)])


def estimated_error_modules(core):
    """Return the number of /dlc_controller/estimated_error/l* topics (n - 2 or 0)."""
    if isinstance(core, DeepJacobianController):
        return core.network.num_modules
    return 0
