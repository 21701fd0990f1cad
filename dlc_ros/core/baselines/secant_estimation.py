r"""
A4: Jacobian estimation from measured increments (Broyden, RLS).

Between two control steps the measured increments Delta x_meas (p,) =
x_k - x_{k-1} and Delta q (m,) = q_k - q_{k-1} satisfy, to first order,
Delta x_meas = J Delta q.  Two classic estimators of J from them
(uncalibrated visual servoing: Hosoda & Asada 1994; Jagersand 1997):

- Broyden's rank-one secant update (``method='broyden'``):

  .. math:: \hat J \leftarrow \hat J + \gamma
            \frac{(\Delta x_{meas} - \hat J\Delta q)\Delta q^T}{\lambda + \Delta q^T\Delta q}

- recursive least squares with forgetting factor rho (``method='rls'``),
  one covariance P (m, m) shared by the p rows:

  .. math:: k = \frac{P\Delta q}{\rho + \Delta q^T P \Delta q},\quad
            \hat J \leftarrow \hat J + (\Delta x_{meas} - \hat J\Delta q)k^T,\quad
            P \leftarrow (P - k\Delta q^T P)/\rho

  with trace(P) capped at ``covariance_limit`` (no wind-up without
  excitation).

The update runs at the start of a step with the newest measurement, then
the control :math:`\dot q = \hat J^\dagger(\dot x_d - k_p\Delta x)` uses the
updated estimate.  An increment with |Delta q| below ``min_increment``
carries too little information against the measurement noise (the secant
divides the residual by |Delta q|^2): it is not used, and the older sample is
kept as the start of the next increment, so slow motion accumulates until
the chord is long enough (with a 0.2 mm camera at 60 Hz a slow joint moves
~1e-4 rad between two poses: one such update is mostly noise).  With a
noisy sensor (``measurement_noise`` sigma > 0, m per axis, the sensor's
datasheet figure) an increment is also too short until the displacement it
predicts, |J_hat Delta q|, reaches ``INCREMENT_SNR`` sigma: the residual's
noise (sigma sqrt(2) per axis) is then a tenth of the signal.

A measured displacement that no motion can produce, |Delta x_meas| >
``max_jacobian_norm`` |Delta q| + INCREMENT_SNR sigma (the point cannot move
faster than its distance from the joint axes allows), is a jump of the
measured point (a tool grasped, a marker moved), not information about J:
it is not used and the next increment starts after it.  Without this gate
one such increment (150 mm over 5e-3 rad) made RLS's estimate explode
(command guard at the grasp, camera+tool, quick lemniscate, seed 2).

The estimate is local: it is what a numerical Jacobian estimator knows, not
a function of q (``jacobian(q)`` returns the current matrix for any q).
"""

import numpy as np

from dlc_ros.core import registry
from dlc_ros.core.pipeline import LEARNING, StepPipeline

METHODS = ('broyden', 'rls')
#: |J_hat dq| / measurement_noise an increment must reach to be used (module docstring)
INCREMENT_SNR = 10.0


class SecantJacobianController(StepPipeline):
    """
    Resolved-rate control with a Broyden or RLS Jacobian estimate.

    ``initial_jacobian`` (p, m); ``method`` 'broyden' | 'rls'; Broyden gain
    ``gamma`` in (0, 1] and regulariser ``regularization`` lambda (rad^2);
    RLS ``forgetting`` rho in (0, 1], ``initial_covariance`` p0 (P = p0 I,
    1/rad^2) and ``covariance_limit`` on trace(P); ``min_increment`` (rad)
    and ``measurement_noise`` (m, per axis of x, 0 = exact) decide when an
    increment is long enough to be used, ``max_jacobian_norm`` (m/rad) when
    it is a jump of the measured point (module docstring).

    The estimate absorbing the newest increment is a candidate: the command
    uses it, and it (with P) is kept only if the step commits.
    """

    capabilities = frozenset({LEARNING})

    def __init__(self, initial_jacobian, config=None, num_joints=3, task_dim=3,
                 method='broyden', gamma=1.0, regularization=1e-9, forgetting=0.98,
                 initial_covariance=1e6, covariance_limit=1e6, min_increment=1e-7,
                 measurement_noise=0.0, max_jacobian_norm=2.0):
        """Set the initial estimate and the estimator's settings."""
        super().__init__(config, num_joints, task_dim)
        if method not in METHODS:
            raise ValueError(f'method {method!r} is not one of {list(METHODS)}')
        if not 0.0 < gamma <= 1.0:
            raise ValueError(f'gamma must be in (0, 1], got {gamma}')
        if not 0.0 < forgetting <= 1.0:
            raise ValueError(f'forgetting must be in (0, 1], got {forgetting}')
        if not (regularization >= 0.0 and initial_covariance > 0.0 and covariance_limit > 0.0):
            raise ValueError('regularization must be >= 0, initial_covariance and '
                             'covariance_limit > 0')
        if not max_jacobian_norm > 0.0:
            raise ValueError(f'max_jacobian_norm must be > 0 m/rad, got {max_jacobian_norm}')
        if not (min_increment >= 0.0 and 0.0 <= measurement_noise < 1.0):
            raise ValueError(f'min_increment must be >= 0 and measurement_noise in [0, 1) m, '
                             f'got {min_increment}, {measurement_noise}')
        self.method = method
        self.name = f'A4_{method}'
        self.gamma, self.regularization = float(gamma), float(regularization)
        self.forgetting = float(forgetting)
        self.initial_covariance = float(initial_covariance)
        self.covariance_limit = float(covariance_limit)
        self.min_increment = float(min_increment)
        self.min_displacement = INCREMENT_SNR * float(measurement_noise)
        self.max_jacobian_norm = float(max_jacobian_norm)
        self.J = np.asarray(initial_jacobian, dtype=float).reshape(
            self.task_dim, self.num_joints).copy()
        self.P = self.initial_covariance * np.eye(self.num_joints)
        self._last = None

    def reset(self, x):
        """Forget the previous sample (the next step only stores one); return True."""
        self._last = None
        return True

    def jacobian(self, q):
        """Return the current estimate (p, m) (independent of q)."""
        return self.J.copy()

    def parameters(self):
        """Return [J_hat (p, m)]."""
        return [self.J]

    def parameter_names(self):
        """Return ['J']."""
        return ['J']

    def set_parameters(self, arrays):
        """Replace J_hat (p, m)."""
        self.J = np.asarray(arrays[0], dtype=float).reshape(self.J.shape).copy()

    def start_from_jacobian(self, J):
        """Take J (p, m) as the estimate (a host's initial Jacobian)."""
        self.set_parameters([J])

    def estimate(self, s):
        """Return J_hat after absorbing the increment since the last sample (a candidate)."""
        s.J_new = s.P_new = None
        s.jump = False
        last = self._last
        if last is None or not self.learning_enabled:
            return self.J
        dq, dxm = s.q - last[0], s.x - last[1]
        reach = self.max_jacobian_norm * np.sqrt(np.dot(dq, dq)) + self.min_displacement
        if np.dot(dxm, dxm) > reach * reach:
            s.jump = True                  # the measured point jumped: restart after it
            return self.J
        if np.dot(dq, dq) < self.min_increment ** 2:
            return self.J
        if self.min_displacement > 0.0:
            pred = self.J @ dq
            if np.dot(pred, pred) < self.min_displacement ** 2:
                return self.J
        if self.method == 'broyden':
            new = self._broyden(dq, dxm)
        else:
            new, s.P_new = self._rls(dq, dxm)
        if not np.all(np.isfinite(new)):
            return self.J
        s.J_new = new
        return new

    def learn(self, s):
        """Return the candidate estimate of :meth:`estimate` (None: no increment)."""
        return None if s.J_new is None else [s.J_new]

    def commit(self, s):
        """Start the next increment here unless this one was too short; keep the RLS P."""
        if (self._last is None or s.J_new is not None or not self.learning_enabled
                or getattr(s, 'jump', False)):
            self._last = (s.q.copy(), s.x.copy())
        if s.P_new is not None and s.J_new is not None:
            self.P = s.P_new

    def _broyden(self, dq, dxm):
        resid = dxm - self.J @ dq
        return self.J + self.gamma * np.outer(resid, dq) / (self.regularization + dq @ dq)

    def _rls(self, dq, dxm):
        """Return (new J_hat, new P) of one RLS step."""
        Pdq = self.P @ dq
        k = Pdq / (self.forgetting + dq @ Pdq)
        resid = dxm - self.J @ dq
        P = (self.P - np.outer(k, Pdq)) / self.forgetting
        P = 0.5 * (P + P.T)                       # keep it symmetric against round-off
        tr = np.trace(P)
        if tr > self.covariance_limit:
            P *= self.covariance_limit / tr
        return self.J + np.outer(resid, k), (P if np.all(np.isfinite(P)) else None)


@registry.register('broyden', "Broyden secant estimate (initial Jacobian: the deep network "
                   'of weights_file at the first joint state)', label='A4_broyden',
                   needs=(registry.INITIAL_JACOBIAN, registry.POSE_NOISE), order=50)
def broyden(config=None, num_joints=3, task_dim=3, initial_jacobian=None, **kwargs):
    """Return a Broyden SecantJacobianController (``initial_jacobian`` (p, m) required)."""
    return SecantJacobianController(initial_jacobian, config, num_joints, task_dim,
                                    method='broyden', **kwargs)


@registry.register('rls', 'recursive least-squares estimate (initial Jacobian as broyden)',
                   label='A4_rls', needs=(registry.INITIAL_JACOBIAN, registry.POSE_NOISE),
                   order=60)
def rls(config=None, num_joints=3, task_dim=3, initial_jacobian=None, **kwargs):
    """Return an RLS SecantJacobianController (``initial_jacobian`` (p, m) required)."""
    return SecantJacobianController(initial_jacobian, config, num_joints, task_dim,
                                    method='rls', **kwargs)
