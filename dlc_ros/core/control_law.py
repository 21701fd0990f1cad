r"""
Kinematic control laws eq16 (region) and eq16a (tracking).

.. math::

    \dot q = \hat J^\dagger \dot x_d - k_p \hat J^T E - k_s \hat J^\dagger S

region (eq16): E = Delta xi (eq17, bound b, exponent N), S = sat(Delta x)
(eq19, width a); tracking (eq16a): E = Delta x, S = sgn(Delta x), with
Delta x = x - x_d.  The same (E, S) pair drives the tracking-layer update
laws (eq25/eq261, eq25a/eq261a) and the modules' observers (eq1/eq1a).
"""

from operator import mul

import numpy as np

from dlc_ros.core.error_functions import region_error, saturation, sign


def error_terms(dx, variant, bound, sat_width, exponent):
    """
    Return (E, S) for error dx (..., p) and variant 'region' | 'tracking'.

    region: (Delta xi(dx; b, N), sat(dx; a)); tracking: (dx, sgn(dx)).
    """
    if variant == 'tracking':
        return dx, sign(dx)
    return region_error(dx, bound, exponent), saturation(dx, sat_width)


def control_command(J, J_pinv, xdot_d, E, S, kp, ks):
    """
    Return the joint velocity command qdot (m,) of eq16 / eq16a.

    J (p, m) estimated Jacobian, J_pinv (m, p) its (damped) pseudo-inverse,
    xdot_d (p,) desired velocity (m/s), E, S (p,) from :func:`error_terms`,
    kp (1/s per m/rad^2 scale), ks (m/s).
    """
    return J_pinv @ (xdot_d - ks * S) - kp * (J.T @ E)


def control_command_rows(J_rows, pinv_rows, xdot_d, E, S, kp, ks):
    """
    Return :func:`control_command` (eq16 / eq16a) from lists of floats, as an (m,) array.

    J_rows: J as p lists of m floats, pinv_rows: J_pinv as m lists of p;
    xdot_d, E, S: p floats each.  The same sums in plain floats, cheaper
    than numpy for the 3-vectors of one step (the step hands over these
    lists: pipeline.Step).
    """
    v = [a - ks * b for a, b in zip(xdot_d, S)]
    if len(v) == 3:
        v0, v1, v2 = v
        e0, e1, e2 = E
        return np.array([p0 * v0 + p1 * v1 + p2 * v2 - kp * (j0 * e0 + j1 * e1 + j2 * e2)
                         for (p0, p1, p2), (j0, j1, j2) in zip(pinv_rows, zip(*J_rows))])
    return np.array([sum(map(mul, row, v)) - kp * sum(map(mul, col, E))
                     for row, col in zip(pinv_rows, zip(*J_rows))])
