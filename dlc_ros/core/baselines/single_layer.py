r"""
A3: single-layer network per Jacobian column with a Lyapunov update.

In the style of Lyu & Cheah (2020), "Data-driven learning for robot control
with unknown Jacobian" (Automatica): each column is linear in its weights,

.. math::

    \hat j_k(q) = \hat W_k \phi(q),\qquad
    \hat J \dot q = \sum_k \hat W_k \phi(q) \dot q_k,\qquad
    \dot{\hat W}_k = L\, \Delta x\, (\phi(q)\dot q_k)^T,

with fixed features phi (h,) = [sigma(V q + c), 1] (V, c random and seeded:
a one-hidden-layer network whose inner layer is frozen), W_k (p, h) and the
control law of the paper, eq16a:
:math:`\dot q = \hat J^\dagger \dot x_d - k_p \hat J^T \Delta x - k_s
\hat J^\dagger \mathrm{sgn}(\Delta x)`, with sgn replaced by the boundary
layer eqS1 (control_law; ``robust_boundary_layer`` > 0) as the deep
controller's (the same law, for a fair comparison).

Sign (Lyapunov): with :math:`\dot x = \sum_k W_k\phi\dot q_k + \epsilon` and
Delta W_k = W_k - W_hat_k, eq16a gives
:math:`\Delta\dot x = -k_p\hat J\hat J^T\Delta x - k_s\mathrm{sgn}(\Delta x)
+ \sum_k \Delta W_k\phi\dot q_k + \epsilon`; for
:math:`V = \tfrac12|\Delta x|^2 + \sum_k \mathrm{tr}(\Delta W_k^T\Delta W_k)/(2L)`
the law cancels the Delta W terms, leaving
:math:`\dot V = -k_p|\hat J^T\Delta x|^2 - k_s|\Delta x|_1 + \Delta x^T\epsilon`.

Integration: explicit Euler over the step's dt, normalised as A2's
(adaptive_jacobian): the step g = dt L is divided by
1 + kappa g |qdot|^2 |phi|^2 (|r|^2 of the regressor r = kron(qdot, phi)),
so one step changes J_hat qdot by less than |Delta x| / kappa.  Why: with
60 Hz poses 30 ms late (the camera condition) the plain step's learning
loop diverged (quick laps, seed 0: circle 94 mm, lemniscate 135 mm; with
kappa = 10: 3.6 and 2.1 mm; ideal sensing 2.87 / 1.14 mm against 2.46 /
0.82 mm plain).  ``normalisation`` kappa = 0 is the plain law.

Large errors (``learning_error_limit`` l of the config, as the deep
controller's; 0 = off): the law learns from
:math:`\nabla P_l(\Delta x) = \Delta x \min(1, l / |\Delta x|)`
(``update_laws.limit_error``), the gradient of the Huber potential
:math:`P_l = |\Delta x|^2/2` for :math:`|\Delta x| \le l`,
:math:`l|\Delta x| - l^2/2` beyond; the control law keeps the whole error.

.. math::

    \dot{\hat W}_k = L\, \nabla P_l(\Delta x)\, (\phi(q)\dot q_k)^T  \quad (eqH1)

With :math:`V = P_l(\Delta x) + \sum_k \mathrm{tr}(\Delta W_k^T\Delta W_k)/(2L)`
the Delta W terms cancel as above and
:math:`\dot V = -k_p s|\hat J^T\Delta x|^2 - k_s s|\Delta x|_1 + \nabla P_l^T\epsilon`,
s = min(1, l / |Delta x|) > 0: the same argument, the same equilibrium, a
rate that no longer grows with the error.  Why: after the 0.15 m tool is
grasped (the ``tool`` condition) Delta x jumps to 120-150 mm and the plain
law, fed the whole error, drove J_hat to rank loss (quick circle, seed 0:
sigma_min(J_hat) 0.28 -> 0.08 m/rad 0.25 s after the grasp, 0.000 at
0.5 s); the command then sat at the velocity limit and the error grew to
277 mm: last lap 188 mm (lemniscate 173 mm).  With l = 0.01 m: 2.4 mm
(lemniscate 1.6 mm); docs/sensing.md.
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.activations import get_activation
from dlc_ros.core.control_law import control_command_rows, layer_width
from dlc_ros.core.error_functions import robust_sign_of_floats
from dlc_ros.core.pipeline import LEARNING, StepPipeline
from dlc_ros.core.update_laws import limit_error


@registry.register('single_layer', 'one linear-in-weights layer per column, Lyapunov update',
                   label='A3_single_layer', order=40)
class SingleLayerController(StepPipeline):
    """
    One linear-in-weights layer per column over fixed random features.

    ``num_features`` h - 1 random sigmoid units plus a constant; inner
    weights V ~ N(0, feature_scale^2), offsets c ~ U(-pi, pi) feature_scale,
    seeded by ``seed``.  ``adaptation_gain`` L > 0 (1/(m s) scale, see the update law);
    ``normalisation`` kappa >= 0 of the step (module docstring; 0 = plain Euler).
    Output weights start at zero unless given (or fitted with :meth:`fit`).
    """

    name = 'A3_single_layer'
    capabilities = frozenset({LEARNING})

    def __init__(self, config=None, num_joints=3, task_dim=3, num_features=64,
                 feature_scale=1.0, adaptation_gain=10.0, seed=0, activation='sigmoid',
                 normalisation=10.0):
        """Draw the fixed features and zero the output weights."""
        super().__init__(config, num_joints, task_dim)
        if num_features < 2:
            raise ValueError(f'num_features must be >= 2, got {num_features}')
        if not adaptation_gain > 0.0:
            raise ValueError(f'adaptation_gain must be > 0, got {adaptation_gain}')
        if not (normalisation >= 0.0 and np.isfinite(normalisation)):
            raise ValueError(f'normalisation must be finite and >= 0, got {normalisation}')
        self.normalisation = float(normalisation)
        rng = np.random.default_rng(seed)
        self.sigma, _ = get_activation(activation)
        self.V = rng.normal(0.0, feature_scale, (num_features - 1, self.num_joints))
        self.c = rng.uniform(-np.pi, np.pi, num_features - 1) * feature_scale
        self.adaptation_gain = float(adaptation_gain)
        self.W = np.zeros((self.num_joints, self.task_dim, num_features))   # W_k = W[k]

    def features(self, q):
        """Return phi(q) (h,) = [sigma(V q + c), 1]."""
        return np.append(self.sigma(self.V @ np.asarray(q, dtype=float) + self.c), 1.0)

    def jacobian(self, q):
        """Return J_hat(q) (p, m), column k = W_k phi(q)."""
        return (self.W @ self.features(q)).T

    def parameters(self):
        """Return [W (m, p, h)]."""
        return [self.W]

    def parameter_names(self):
        """Return ['W']."""
        return ['W']

    def set_parameters(self, arrays):
        """Replace the output weights W (m, p, h)."""
        self.W = np.asarray(arrays[0], dtype=float).reshape(self.W.shape).copy()

    def fit(self, q, qdot, xdot, ridge=1e-6):
        """
        Least-squares fit of W to samples: q, qdot (K, m), xdot (K, p).

        Minimises sum |xdot - J_hat(q) qdot|^2 + ridge |W|^2 (offline
        pre-training on the same data as the deep network); returns the RMS
        residual (m/s).
        """
        q, qdot, xdot = (np.asarray(a, dtype=float) for a in (q, qdot, xdot))
        phi = np.append(self.sigma(q @ self.V.T + self.c), np.ones((len(q), 1)), axis=1)
        # xdot = sum_k W_k phi qdot_k = Theta^T r with r = kron(qdot, phi) (K, m h).
        r = (qdot[:, :, None] * phi[:, None, :]).reshape(len(q), -1)
        A = r.T @ r + ridge * np.eye(r.shape[1])
        theta = np.linalg.solve(A, r.T @ xdot)                   # (m h, p)
        self.W = theta.reshape(self.num_joints, -1, self.task_dim).transpose(0, 2, 1).copy()
        resid = xdot - r @ theta
        return float(np.sqrt(np.mean(np.sum(resid ** 2, axis=1))))

    def estimate(self, s):
        """Return J_hat(q); the features are kept for the update."""
        s.phi = self.features(s.q)
        return (self.W @ s.phi).T

    def command(self, s):
        """Return eq16a with the single-layer estimate."""
        dx = s.dx.tolist()
        c = self.config
        return control_command_rows(s.J_rows, s.pinv_rows, s.xdot_d.tolist(), dx,
                                    robust_sign_of_floats(dx, layer_width(c, s.dt)), s.kp,
                                    c.ks)

    def learn(self, s):
        """Return [W + dt L grad P_l(dx) (phi qdot_k)^T / m] for every column k (eqH1)."""
        e = limit_error(s.dx, self.config.learning_error_limit)     # eqH1 (0: dx)
        rate = e[None, :, None] * (s.qdot[:, None, None] * s.phi[None, None, :])
        g = s.dt_learn * self.adaptation_gain
        m = 1.0 + self.normalisation * g * float(s.qdot @ s.qdot) * float(s.phi @ s.phi)
        return [self.W + (g / m) * rate]
