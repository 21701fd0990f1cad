r"""
Safety factors applied inside the core, each a small pure function.

Order in the controller (see controller.py): input finiteness, damped
pseudo-inverse, control law, command finiteness and divergence bound,
whole-vector velocity scaling.

Damped least squares (Nakamura & Hanafusa; Maciejewski & Klein):

.. math::

    \hat J^\dagger = V\,\mathrm{diag}\!\left(
        \frac{\sigma_i}{\sigma_i^2 + \lambda^2}\right) U^T
      = \hat J^T (\hat J \hat J^T + \lambda^2 I)^{-1},\qquad
    \lambda^2 = \lambda_{max}^2\left(1 - (\sigma_{min}/\epsilon)^2\right)
    \ \text{if}\ \sigma_{min} < \epsilon,\ 0\ \text{otherwise}

so the plain pseudo-inverse is used away from singularities and damping
ramps in smoothly (continuous in sigma_min) below the threshold epsilon
(``damping_sigma_threshold``, m/rad).
"""

import math

import numpy as np

try:   # the LAPACK gufunc behind np.linalg.svd(full_matrices=False), without its wrapper
    from numpy.linalg._umath_linalg import svd_s as _svd_reduced
except ImportError:  # pragma: no cover - another numpy layout: the public call
    def _svd_reduced(J):
        return np.linalg.svd(J, full_matrices=False)


def all_finite(*arrays):
    """Return True when every element of every array is finite."""
    # A sum is non-finite iff an element is (or the sum overflows, also unsafe).
    if len(arrays) == 1:
        return math.isfinite(arrays[0].sum())
    return math.isfinite(np.concatenate(arrays, axis=None).sum())


def damped_pinv(J, sigma_threshold, lambda_max):
    """
    Return (J_pinv (m, p), singular values (min(p, m),), damped flag) for J (p, m).

    Damping engages only when sigma_min < sigma_threshold (see module doc).
    """
    # Same LAPACK routine and result as np.linalg.svd; its Python wrapper (type
    # and shape checks on an array the step already checked) was half the time.
    U, s, Vt = _svd_reduced(J)
    s_min = float(s[-1])
    damped = s_min < sigma_threshold
    if damped:
        lam2 = lambda_max * lambda_max * (1.0 - (s_min / sigma_threshold) ** 2)
        inv_s = s / (s * s + lam2)
    else:
        inv_s = 1.0 / s
    Vt *= inv_s[:, None]                    # Vt is this call's own array
    return Vt.T @ U.T, s, damped


def condition_number(singular_values):
    """Return sigma_max / sigma_min (inf when sigma_min is 0)."""
    s_min = float(singular_values[-1])
    return float(singular_values[0]) / s_min if s_min > 0.0 else math.inf


def scale_to_velocity_limit(qdot, limit):
    """
    Return (qdot scaled, scaled flag) so that max_i |qdot_i| <= limit.

    The whole vector is scaled, keeping the task-space direction (as MoveIt
    Servo does); limit (rad/s) is a scalar or per-joint (m,).
    """
    if isinstance(limit, (float, int)) or np.ndim(limit) == 0:
        ratio = max(map(abs, qdot.tolist())) / limit
    else:
        ratio = float(np.max(np.abs(qdot) / limit))
    if ratio > 1.0:
        return qdot / ratio, True
    return qdot, False


def as_vector(v, n):
    """Return v as a float (n,) array (no copy when it already is one)."""
    if type(v) is np.ndarray and v.shape == (n,) and v.dtype == np.float64:
        return v
    return np.asarray(v, dtype=float).reshape(n)


def step_inputs(m, p, q, qdot, x, x_d, xdot_d, dt, t):
    """
    Convert one step's inputs: q, qdot (m,); x, x_d, xdot_d (p,); dt, t floats.

    Raises TypeError or ValueError (wrong shape or type); finiteness is
    checked separately by :func:`input_problem`, after the caller's latched
    fault check.
    """
    return (as_vector(q, m), as_vector(qdot, m), as_vector(x, p), as_vector(x_d, p),
            as_vector(xdot_d, p), float(dt), float(t))


def input_problem(q, qdot, x, x_d, xdot_d, dt, t):
    """Return why converted step inputs are unusable ('' when they are fine)."""
    if not all_finite(q, qdot, x, x_d, xdot_d) or not math.isfinite(t):
        return 'non-finite input (q, qdot, x, x_d, xdot_d or t)'
    if not (math.isfinite(dt) and dt > 0.0):
        return f'dt = {dt} s must be finite and > 0'
    return ''
