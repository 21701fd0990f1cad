"""
Error shaping functions of Section 2 and the gain schedule of Section 4.

- Region error (eq17): ``xi_i = max(0, dx_i^2 / b_i^2 - 1)^(N-1) dx_i``.
- Smooth saturation (eq19): ``sin(pi dx_i / (2 a_i))`` for |dx_i| < a_i,
  ``sgn(dx_i)`` otherwise (a_i <= b_i).
- Potentials: region ``P = sum_i max(0, dx_i^2/b_i^2 - 1)^N / (2N)`` (eq11),
  whose gradient is the region error / b^2 (eq11 says the region error;
  the constant factor is the paper's); tracking ``P = sum_i dx_i^2 / 2``
  (eq9ab, eq10ab).
- k_p ramp (Section 4): ``(k_T - k_0)(-2 s^3 + 3 s^2) + k_0`` with
  s = t / T for t < T, ``k_T`` after.

Every function is elementwise over arrays of any shape (b and a broadcast).
"""

import math

import numpy as np


def region_error(dx, b, N):
    """Return the region error Delta xi (eq17), same shape as dx."""
    dx = np.asarray(dx, dtype=float)
    t = np.maximum(0.0, dx * dx / (b * b) - 1.0)
    return t ** (N - 1) * dx


def region_error_derivative(dx, b, N):
    """Return d xi_i / d dx_i (elementwise), used by the implicit observer step."""
    dx = np.asarray(dx, dtype=float)
    r2 = dx * dx / (b * b)
    t = np.maximum(0.0, r2 - 1.0)
    inside = r2 > 1.0
    # d/ddx [t^(N-1) dx] = t^(N-1) + (N-1) t^(N-2) * 2 r2 (outside the region).
    grad = t ** (N - 1) + np.where(inside, (N - 1) * 2.0 * r2 * t ** max(N - 2, 0), 0.0)
    return np.where(inside, grad, 0.0)


def saturation(dx, a):
    """Return the smooth saturation sat(dx) (eq19), values in [-1, 1]."""
    # sin(pi/2 * clip(dx/a, -1, 1)) equals eq19 exactly: sin(+-pi/2) = +-1 = sgn(dx).
    dx = np.asarray(dx, dtype=float)
    return np.sin((0.5 * np.pi / a) * np.minimum(np.maximum(dx, -a), a))


def sign(dx):
    """Return sgn(dx) of eq16a / eq1a (0 at 0)."""
    return np.sign(np.asarray(dx, dtype=float))


def robust_sign(dx, phi):
    """
    Return S of eq16a's robust term: sgn(dx) for phi = 0, else sat(dx) of eq19, width phi.

    The boundary layer of control_law (eqS1): phi (m) > 0 replaces the relay
    by the paper's own smooth saturation with a_i = phi.
    """
    if phi > 0.0:
        return saturation(dx, phi)
    return sign(dx)


def robust_sign_of_floats(values, phi):
    """Return :func:`robust_sign` (eqS1) for a short list of floats, as a list."""
    if phi > 0.0:
        return saturation_of_floats(values, phi)
    return [(v > 0.0) - (v < 0.0) for v in values]


def saturation_of_floats(values, a):
    """Return :func:`saturation` (eq19, width a > 0) for a short list of floats, as a list."""
    k = 0.5 * math.pi / a
    return [math.sin(k * min(max(v, -a), a)) for v in values]


def region_terms_of_floats(values, b, N, a=None):
    """
    Return (xi list, P, sat list) of eq17, eq11, eq19 for a short list of floats.

    The region error of eq17, the potential of eq11 (as region_potential)
    and the saturation of eq19 (as saturation) with scalar
    b and a, in plain floats: cheaper than numpy for the p = 3 vectors of
    one control step.  sat list is None when a is None.
    """
    b2 = b * b
    xi, pot = [], 0.0
    for v in values:
        t = v * v / b2 - 1.0
        if not t > 0.0:
            t = 0.0
        tn1 = t ** (N - 1)
        xi.append(tn1 * v)
        pot += tn1 * t
    sat = None if a is None else saturation_of_floats(values, a)
    return xi, pot / (2.0 * N), sat


def region_potential(dx, b, N):
    """Return the region potential P(dx) of eq11 (scalar; sum over the last axis)."""
    dx = np.asarray(dx, dtype=float)
    t = np.maximum(0.0, dx * dx / (b * b) - 1.0)
    return (t ** N).sum(axis=-1) / (2.0 * N)


def tracking_potential(dx):
    """Return the quadratic potential P(dx) = |dx|^2 / 2 of eq9ab / eq10ab."""
    dx = np.asarray(dx, dtype=float)
    return 0.5 * (dx * dx).sum(axis=-1)


def kp_ramp(t, k_initial, k_final, duration):
    """
    Return the proportional gain k_p = k_pl at time t (Section 4).

    Smooth cubic from k_initial at t <= 0 to k_final at t >= duration (s);
    the slope is zero at both ends.
    """
    s = min(max(t / duration, 0.0), 1.0)
    return (k_final - k_initial) * (-2.0 * s ** 3 + 3.0 * s ** 2) + k_initial
