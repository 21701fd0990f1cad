"""
Scalar time-scaling profiles s(u) on u in [0, 1] with their derivatives.

Both start and end at rest (s'(0) = s'(1) = 0), so a path scaled by them has
a continuous desired velocity at its ends.  The cubic is the one of the
paper's experiment section (Matsuno and Cheah, Section 4): it shapes both the
lemniscate's angle theta(t) and the region controller's k_p ramp.
"""

import numpy as np


def smooth_cubic(u):
    """
    Return (s, ds/du) of the cubic s(u) = -2 u^3 + 3 u^2 (Section 4).

    ``u`` is clipped to [0, 1]; array-valued ``u`` of any shape is accepted and
    both results have its shape.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return -2.0 * u ** 3 + 3.0 * u ** 2, -6.0 * u ** 2 + 6.0 * u


def quintic(u):
    """
    Return (s, ds/du) of the minimum-jerk quintic s(u) = 10u^3 - 15u^4 + 6u^5.

    Zero velocity and acceleration at both ends; ``u`` is clipped to [0, 1].
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    s = u ** 3 * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * u ** 2 * (1.0 - u) ** 2
    return s, ds
