r"""
A2: adaptive Jacobian control with known kinematic structure (kinematic level).

Cheah, Liu & Slotine (2006), "Adaptive Jacobian tracking control of robots
with uncertainties in kinematic, dynamic and actuator models", reduced to
the kinematic level used by the paper (eq00):

.. math::

    \dot q = \hat J^\dagger(q, \hat\theta)(\dot x_d - k_p \Delta x),\qquad
    \dot{\hat\theta} = L\, Y^T(q, \dot q)\, \Delta x,

with :math:`\hat J(q,\hat\theta)\dot q = Y(q,\dot q)\hat\theta` linear in the
unknown non-zero link lengths theta (n_theta,) of the arm's DH table,
passed in by the host (:mod:`dlc_ros.core.baselines.dh_regressor`),
Delta x = x - x_d (p,),
L > 0 the adaptation gain (n_theta,) or scalar.

Sign (Lyapunov): with Delta theta = theta - theta_hat and J_hat square and
invertible, :math:`\Delta\dot x = J\dot q - \dot x_d = -k_p\Delta x +
Y\Delta\theta`.  For :math:`V = \tfrac12\Delta x^T\Delta x +
\tfrac12\Delta\theta^T L^{-1}\Delta\theta` the law above gives
:math:`\dot V = -k_p \Delta x^T\Delta x \le 0`, so Delta x -> 0 (Barbalat)
while theta_hat stays bounded.  The opposite sign makes V grow.

Integration: explicit Euler over the step's dt, from the same theta_hat that
produced the command, normalised (a normalised gradient law):

.. math::

    \hat\theta \leftarrow \hat\theta + \frac{g\,Y^T\Delta x}{1 + \kappa\, g\,\|Y\|_F^2},
    \qquad g = dt\,\max(L),

so one step changes the predicted task velocity :math:`Y\hat\theta` by at
most about :math:`\|\Delta x\|/\kappa`.  Why: the plain step's discrete loop
gain :math:`dt\,L\,\|Y\|^2` is ~0.2 at 500 Hz but ~1.7 at 60 Hz with a
30 ms late pose (the camera condition, docs/sensing.md), and the plain law
diverged there (quick circle, seed 0: 173 mm, command guard at t = 6.7 s);
after a 0.15 m tool the 150 mm error moved theta_hat so fast that J_hat
passed a singularity.  A positive scalar factor keeps the law's sign (the
Lyapunov argument above); ``normalisation`` kappa = 0 is the plain law.
kappa = 30 (default): with 10 one of 3 seeds still lost the path after the
tool grasp (quick lemniscate seed 1, circle seed 2: command guard); 30 keeps
them (0.29 / 0.40 mm) at a cost (quick circle, seed 0: ideal 0.19 mm
against 0.11 mm at 10, camera 1.12 against 0.51 mm).
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.baselines.dh_regressor import DHRegressor, regressor_from_basis
from dlc_ros.core.pipeline import LEARNING, StepPipeline


@registry.register('adaptive_jacobian',
                   "Cheah et al. adaptive Jacobian on the robot's DH structure (leading "
                   'joints controlled)', label='A2_adaptive_jacobian',
                   needs=(registry.KINEMATIC_STRUCTURE,), order=30)
class AdaptiveJacobianController(StepPipeline):
    """
    Known-structure adaptive Jacobian controller for the leading joints of a DH arm.

    ``dh_table``: the arm's standard DH table (``d``, ``a``, ``alpha``
    attributes), the known structure, passed in by the host;
    ``fixed_angles`` (n - m,): the angles of the joints not controlled,
    assumed by the structure; ``initial_theta`` (n_theta,) m: the initial
    length estimates (``regressor.names`` order; default the table's own
    lengths, i.e. no kinematic error); ``adaptation_gain`` L (scalar or
    (n_theta,)) > 0; ``normalisation`` kappa >= 0 of the step (module
    docstring; 0 = plain explicit Euler).
    """

    name = 'A2_adaptive_jacobian'
    capabilities = frozenset({LEARNING})

    def __init__(self, config=None, num_joints=3, task_dim=3, dh_table=None,
                 fixed_angles=None, initial_theta=None, adaptation_gain=1000.0,
                 normalisation=30.0):
        """Build the regressor and set the initial estimates."""
        super().__init__(config, num_joints, task_dim)
        if task_dim != 3:
            raise ValueError(f'the DH position regressor has task_dim 3, got {task_dim}')
        if dh_table is None or fixed_angles is None:
            raise ValueError('adaptive_jacobian needs the kinematic structure: dh_table and '
                             'fixed_angles')
        self.regressor = DHRegressor(dh_table.d, dh_table.a, dh_table.alpha, num_joints,
                                     fixed_angles)
        if initial_theta is None:
            initial_theta = self.regressor.true_theta
        self.theta = np.asarray(initial_theta, dtype=float).reshape(
            self.regressor.num_parameters).copy()
        gain = np.broadcast_to(np.asarray(adaptation_gain, dtype=float), self.theta.shape)
        if not np.all(np.isfinite(gain)) or np.any(gain <= 0.0):
            raise ValueError(f'adaptation_gain must be finite and > 0, got {adaptation_gain}')
        self.adaptation_gain = gain.copy()
        if not normalisation >= 0.0 or not np.isfinite(normalisation):
            raise ValueError(f'normalisation must be finite and >= 0, got {normalisation}')
        self.normalisation = float(normalisation)
        self._gain_max = float(gain.max())

    def jacobian(self, q):
        """Return J_hat(q, theta_hat) (3, m)."""
        return self.regressor.jacobian(q, self.theta)

    def parameters(self):
        """Return [theta_hat (n_theta,)]."""
        return [self.theta]

    def parameter_names(self):
        """Return ['theta'] (norm of the length estimates, m)."""
        return ['theta']

    def set_parameters(self, arrays):
        """Replace theta_hat."""
        self.theta = np.asarray(arrays[0], dtype=float).reshape(self.theta.shape).copy()

    def theta_dict(self):
        """Return {name: estimate (m)} of the current length estimates."""
        return dict(zip(self.regressor.names, self.theta.tolist()))

    def estimate(self, s):
        """Return J_hat(q, theta_hat); one basis evaluation serves the regressor too."""
        s.basis = self.regressor.basis(s.q)
        return np.tensordot(self.theta, s.basis, axes=1)

    def learn(self, s):
        """Return [theta_hat + dt L Y^T dx / m] (normalised Euler step, module docstring)."""
        Y = regressor_from_basis(s.basis, s.qdot)          # (3, n_theta)
        m = 1.0 + self.normalisation * s.dt_learn * self._gain_max * float(np.vdot(Y, Y))
        return [self.theta + (s.dt_learn / m) * self.adaptation_gain * (Y.T @ s.dx)]
