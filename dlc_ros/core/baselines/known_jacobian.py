r"""
A0: known-Jacobian resolved-rate control (the ceiling; evaluation only).

.. math::  \dot q = J^\dagger(q)\,(\dot x_d - k_p \Delta x),\qquad \Delta x = x - x_d

with the TRUE position Jacobian J(q) (p, m) supplied by a callable: the
simulator's ground truth (``/sim/jacobian``, :meth:`ArmSim.jacobian`) or
a robot description's ``position_jacobian``.  With J exact the
closed loop is the linear error dynamics dx' = -k_p dx (Remark after
Theorem 1 of the paper: the first two terms of eq16 with J known).
Nothing is learned.  J^+ is the core's damped pseudo-inverse.  With
``core_kernel`` numba the step runs compiled (kernels.oracle_step).
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.pipeline import StepPipeline


@registry.register('known_jacobian',
                   "EVALUATION ONLY: the simulator's true Jacobian (subscribes /sim/jacobian, "
                   'zero command until one arrives)',
                   label='A0_known_jacobian', needs=(registry.TRUE_JACOBIAN,), order=10)
class KnownJacobianController(StepPipeline):
    """
    Resolved-rate control with the true Jacobian ``jacobian_fn(q) -> (p, m)``.

    The callable is evaluated at the controller's joint angles q (m,); a
    callable that reads the simulator's own state may ignore q.
    """

    name = 'A0_known_jacobian'
    jacobian_is_input = True

    def __init__(self, config=None, num_joints=3, task_dim=3, jacobian_fn=None):
        """Keep the true-Jacobian callable and the shared settings."""
        super().__init__(config, num_joints, task_dim)
        if not callable(jacobian_fn):
            raise TypeError('jacobian_fn must be callable: q (m,) -> J (p, m)')
        self.jacobian_fn = jacobian_fn
        self.select_kernel(self.config.core_kernel)

    def jacobian(self, q):
        """Return the true Jacobian (p, m) from the callable."""
        J = np.asarray(self.jacobian_fn(np.asarray(q, dtype=float)), dtype=float)
        return J.reshape(self.task_dim, self.num_joints)
