"""
The controller the ``dlc_controller`` node hosts, chosen by ``controller_type``.

``deep`` is :class:`dlc_ros.core.controller.DeepJacobianController` (eq1,
eq9-eq261, eq16/eq16a); the other names are the issue-8 baselines of
:func:`dlc_ros.core.baselines.make_baseline`.  This module adds what the node
must supply on top of the core:

- ``known_jacobian`` (A0, evaluation only): the true Jacobian is the latest
  ``/sim/jacobian`` message (3x6 row-major, UR joint order), of which the
  columns of the controlled joints are kept (:class:`SimJacobian`); until one
  arrives the node commands zero velocity (WARN).  No other type subscribes it.
- ``broyden`` / ``rls`` (A4): the initial estimate is the Jacobian of the
  deep network (``weights_file``, or the seeded random initialisation if
  empty) at the first joint angles stepped, so the estimator starts where
  the pre-trained controller would; the first /sim/jacobian would leak the
  ground truth into a baseline that must not see it.
- ``frozen_network`` / ``tracking_only`` load ``weights_file``; ``deep`` too.
"""

import numpy as np

from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.ros.controller_params import CONTROLLER_TYPES, UR_JOINTS


class SimJacobian:
    """
    The latest ground-truth Jacobian (p, m) of the controlled joints.

    ``columns``: index of each controlled joint in the UR order of the
    /sim/jacobian message (p x 6, row-major).
    """

    def __init__(self, columns, task_dim=3, num_ur_joints=6):
        """Start with no Jacobian (:attr:`ready` False)."""
        self.columns = list(columns)
        self.shape = (task_dim, num_ur_joints)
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


def build_controller(kind, config, controlled, weights_file=''):
    """
    Return (core, sim_jacobian or None, seed network or None) for ``kind``.

    ``controlled``: the m joints driven (names of UR_JOINTS).  The seed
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
        missing = [j for j in controlled if j not in UR_JOINTS]
        if missing:
            raise ValueError(f'known_jacobian: controlled joints {missing} are not UR joints '
                             f'{list(UR_JOINTS)} (the columns of /sim/jacobian)')
        source = SimJacobian([UR_JOINTS.index(j) for j in controlled])
        return make_baseline(kind, config, m, 3, jacobian_fn=source), source, None
    if kind == 'adaptive_jacobian' and list(controlled) != list(UR_JOINTS[:m]):
        raise ValueError(f'adaptive_jacobian needs the leading UR joints as controlled_joints '
                         f'(its regressor holds the others fixed), got {list(controlled)}')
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
