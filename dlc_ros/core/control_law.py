r"""
Kinematic control laws eq16 (region) and eq16a (tracking).

.. math::

    \dot q = \hat J^\dagger \dot x_d - k_p \hat J^T E - k_s \hat J^\dagger S

region (eq16): E = Delta xi (eq17, bound b, exponent N), S = sat(Delta x)
(eq19, width a); tracking (eq16a): E = Delta x, S = sgn(Delta x), with
Delta x = x - x_d.  The same (E, S) pair drives the tracking-layer update
laws (eq25/eq261, eq25a/eq261a) and the modules' observers (eq1/eq1a).
"""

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
