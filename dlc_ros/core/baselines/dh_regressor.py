r"""
Position regressor of a standard-DH arm: the known kinematic structure of A2.

The flange position of a standard-DH arm is linear in the link lengths::

    x(q) = sum_i a_i x_i(q) + d_i z_{i-1}(q)

where x_i, z_i are the unit axes of DH frame i, which depend only on the
joint angles and the (known) twists alpha.  Differentiating with
``dx_i/dq_k = z_{k-1} x x_i`` (k <= i) gives the regressor of Cheah et al.
(2006), "Adaptive Jacobian tracking control of robots with uncertainties in
kinematic, dynamic and actuator models", kinematic level:

.. math::  \hat J(q, \hat\theta)\dot q = Y(q, \dot q)\hat\theta,
           \qquad \hat J(q, \hat\theta) = \sum_j \hat\theta_j B_j(q)

with basis Jacobians B_j (p, m).  Only the first ``m`` joints move; the
remaining joints are held at fixed angles, part of the known structure.

The parameters are the non-zero lengths of the table the caller passes in
(:func:`length_parameters`): every a_i, then every d_i but d_1 (along the
fixed z_0, it has no effect on the velocity).  This module knows no arm.
"""

import numpy as np


def length_parameters(d, a):
    """
    Return (names, kinds, indices, values) of the lengths theta of a DH table.

    names like 'a2', 'd4' (1-based joint index); kinds 'a' or 'd'.
    """
    params = [('a', i + 1, v) for i, v in enumerate(a) if v != 0.0]
    params += [('d', i + 1, v) for i, v in enumerate(d) if v != 0.0 and i > 0]
    names = tuple(f'{k}{i}' for k, i, _ in params)
    return (names, tuple(k for k, _, _ in params), np.array([i for _, i, _ in params]),
            np.array([v for _, _, v in params], dtype=float))


def _rotations(q, alpha):
    """Return the n + 1 rotations R_0..R_n of DH frames base..flange."""
    out = np.empty((len(alpha) + 1, 3, 3))
    out[0] = np.eye(3)
    for i, (qi, al) in enumerate(zip(q, alpha)):
        ct, st, ca, sa = np.cos(qi), np.sin(qi), np.cos(al), np.sin(al)
        out[i + 1] = out[i] @ np.array([[ct, -st * ca, st * sa],
                                        [st, ct * ca, -ct * sa],
                                        [0.0, sa, ca]])
    return out


class DHRegressor:
    """
    Basis Jacobians B_j(q) of the flange position of a DH arm in its link lengths.

    ``d``, ``a``, ``alpha`` (n,): the arm's DH table (only alpha and which
    lengths are non-zero are used as structure; :attr:`true_theta` keeps the
    table's lengths).  ``num_joints`` (m) leading joints are controlled; the
    others are fixed at ``fixed_angles`` (n - m,).
    """

    def __init__(self, d, a, alpha, num_joints, fixed_angles):
        """Set the structure, the controlled joint count and the fixed angles."""
        self.alpha = np.asarray(alpha, dtype=float)
        n = len(self.alpha)
        if not 1 <= num_joints <= n:
            raise ValueError(f'num_joints must be in [1, {n}], got {num_joints}')
        self.num_joints = int(num_joints)
        self.fixed_angles = np.asarray(fixed_angles, dtype=float).reshape(n - num_joints)
        self.names, kinds, index, self.true_theta = length_parameters(d, a)
        self.num_parameters = len(self.names)
        self._is_a = np.array([k == 'a' for k in kinds])
        # Frame whose axis carries the length: x_i for a_i, z_{i-1} for d_i.
        self._frame = np.where(self._is_a, index, index - 1)
        # _moves[j, k]: joint k + 1 moves parameter j's vector (k < frame).
        self._moves = (np.arange(n)[None, :] < self._frame[:, None]).astype(float)

    def basis(self, q):
        """
        Return B (n_theta, 3, m) with J(q, theta) = sum_j theta_j B[j].

        q: (m,) angles of the controlled joints, rad.
        """
        full_q = np.concatenate([np.asarray(q, dtype=float).reshape(self.num_joints),
                                 self.fixed_angles])
        rot = _rotations(full_q, self.alpha)
        axes_z = rot[:, :, 2]
        # a_i moves along x_i, d_i along z_{i-1} (frame _frame[j]).
        vecs = np.where(self._is_a[:, None], rot[self._frame, :, 0], rot[self._frame, :, 2])
        m = self.num_joints
        # dvec/dq_k = z_{k-1} x vec for the joints k that move it (mask).
        cols = np.cross(axes_z[None, :m, :], vecs[:, None, :])       # (n_theta, m, 3)
        cols *= self._moves[:, :m, None]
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
