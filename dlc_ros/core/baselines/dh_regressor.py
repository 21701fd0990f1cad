r"""
UR5e position regressor: the known kinematic structure of baseline A2.

The tool0 position of a standard-DH arm is linear in the link lengths::

    x(q) = sum_i a_i x_i(q) + d_i z_{i-1}(q)

where x_i, z_i are the unit axes of DH frame i, which depend only on the
joint angles and the (known) twists alpha.  Differentiating with
``dx_i/dq_k = z_{k-1} x x_i`` (k <= i) gives the regressor of Cheah et al.
(2006), "Adaptive Jacobian tracking control of robots with uncertainties in
kinematic, dynamic and actuator models", kinematic level:

.. math::  \hat J(q, \hat\theta)\dot q = Y(q, \dot q)\hat\theta,
           \qquad \hat J(q, \hat\theta) = \sum_j \hat\theta_j B_j(q)

with basis Jacobians B_j (p, m).  Only the first ``m`` joints move; the
remaining (wrist) joints are held at fixed angles, part of the known
structure.  d1 has no effect on the velocity and is not a parameter.
"""

import numpy as np

from dlc_ros.robots.ur5e import A, ALPHA, D, HOME_Q, link_frames

#: Parameter names, in the order of theta.
PARAMETER_NAMES = ('a2', 'a3', 'd4', 'd5', 'd6')
#: (kind, DH joint index i, 1-based) of each parameter.
_PARAMETERS = (('a', 2), ('a', 3), ('d', 4), ('d', 5), ('d', 6))
_IS_A = np.array([kind == 'a' for kind, _ in _PARAMETERS])
#: Frame whose axis carries the length: x_i for a_i, z_{i-1} for d_i.
_FRAME = np.array([i if kind == 'a' else i - 1 for kind, i in _PARAMETERS])
#: _MOVES[j, k]: joint k + 1 moves parameter j's vector (a_i: k < i, d_i: k < i - 1).
_MOVES = np.array([[1.0 if k < f else 0.0 for k in range(6)] for f in _FRAME])


def true_parameters():
    """Return the UR5e's published lengths theta (5,) in PARAMETER_NAMES order, m."""
    return np.array([A[i - 1] if kind == 'a' else D[i - 1] for kind, i in _PARAMETERS])


class UR5eRegressor:
    """
    Basis Jacobians B_j(q) of the UR5e tool0 position in the link lengths.

    ``num_joints`` (m) leading joints are controlled; the others are fixed at
    ``fixed_angles`` (6 - m,), default the paper's home wrist angles.
    """

    def __init__(self, num_joints=3, fixed_angles=None):
        """Set the controlled joint count and the fixed angles of the rest."""
        if not 1 <= num_joints <= 6:
            raise ValueError(f'num_joints must be in [1, 6], got {num_joints}')
        self.num_joints = int(num_joints)
        if fixed_angles is None:
            fixed_angles = HOME_Q[num_joints:]
        self.fixed_angles = np.asarray(fixed_angles, dtype=float).reshape(6 - num_joints)
        self.num_parameters = len(_PARAMETERS)

    def basis(self, q):
        """
        Return B (n_theta, 3, m) with J(q, theta) = sum_j theta_j B[j].

        q: (m,) angles of the controlled joints, rad.
        """
        full_q = np.concatenate([np.asarray(q, dtype=float).reshape(self.num_joints),
                                 self.fixed_angles])
        # Rotations do not depend on the lengths: the true table is used only
        # for its twists alpha; the translations are discarded.
        frames = link_frames(full_q, D, A, ALPHA)
        axes_z = frames[:, :3, 2]
        # a_i moves along x_i, d_i along z_{i-1} (frame _FRAME[j]).
        vecs = np.where(_IS_A[:, None], frames[_FRAME, :3, 0], frames[_FRAME, :3, 2])
        m = self.num_joints
        # dvec/dq_k = z_{k-1} x vec for the joints k that move it (mask).
        cols = np.cross(axes_z[None, :m, :], vecs[:, None, :])       # (n_theta, m, 3)
        cols *= _MOVES[:, :m, None]
        return cols.transpose(0, 2, 1)

    def jacobian(self, q, theta):
        """Return J_hat(q, theta) (3, m) for parameters theta (n_theta,)."""
        return np.tensordot(np.asarray(theta, dtype=float), self.basis(q), axes=1)

    def regressor(self, q, qdot):
        """Return Y(q, qdot) (3, n_theta) with Y theta = J(q, theta) qdot."""
        return regressor_from_basis(self.basis(q), qdot)


def regressor_from_basis(basis, qdot):
    """Return Y (3, n_theta) = [B_j qdot]_j from a basis (n_theta, 3, m)."""
    return np.einsum('jpk,k->pj', basis, np.asarray(qdot, dtype=float))
