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
    # A sum is non-finite iff an element is (or the sum overflows, also unsafe).  For the
    # short vectors of a step a Python sum of tolist() is cheaper than a numpy reduction.
    total = 0.0
    for a in arrays:
        total += sum(a.tolist()) if a.ndim == 1 and a.size <= 32 else float(a.sum())
    return math.isfinite(total)


def damped_pinv(J, sigma_threshold, lambda_max):
    """
    Return (J_pinv (m, p), singular values (min(p, m),), damped flag) for J (p, m).

    Damping engages only when sigma_min < sigma_threshold (see module doc).
    A 3 x m J (m >= 3) takes the closed form of :func:`damped_pinv_p3`; any
    other shape, or a J that closed form cannot do to round-off, the SVD
    (:func:`damped_pinv_svd`).
    """
    if J.ndim == 2 and J.shape[0] == 3 and J.shape[1] >= 3:
        fast = damped_pinv_p3(J.tolist(), sigma_threshold, lambda_max)
        if fast is not None:
            return np.array(fast[0]), np.array(fast[1]), fast[2]
    return damped_pinv_svd(J, sigma_threshold, lambda_max)


def damped_pinv_svd(J, sigma_threshold, lambda_max):
    """Return damped_pinv's (J_pinv, singular values, damped) by the SVD (any shape)."""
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


#: The closed form of damped_pinv_p3 hands over to the SVD beyond these (see there).
_GAP_MIN = 1e-9           # 1 + r: lambda_1 and lambda_2 of J J^T (nearly) coincide
_SPLIT_MIN = 1e-8         # (lambda_2 - lambda_3)^2 / (lambda_2 + lambda_3)^2
_RANK2_MIN = 1e-5         # lambda_2 / lambda_1
_KAPPA_MAX = 1e6          # condition number of the 3 x 3 matrix inverted


def damped_pinv_p3(rows, sigma_threshold, lambda_max):
    r"""
    Return damped_pinv of a 3 x m J (m >= 3) given as row lists, or None.

    Result as plain floats: (J_pinv as m lists of 3, (sigma_1, sigma_2,
    sigma_3) descending, damped); None when the closed form would lose
    accuracy (the caller then takes the SVD).  No LAPACK call.  For the rows
    of J, A = J J^T (3 x 3, symmetric) has the eigenvalues lambda_i =
    sigma_i^2: lambda_1 from the trigonometric solution of the
    characteristic cubic (well conditioned for the largest root unless
    lambda_1 ~ lambda_2), then lambda_2, lambda_3 as the roots of
    t^2 - (tr A - lambda_1) t + det(A) / lambda_1, lambda_3 = det(A) /
    (lambda_1 lambda_2) by Vieta, with det(A) = det(J)^2 when J is square:
    sigma_min stays accurate relative to itself near a singularity, where
    the cubic's smallest root would not.  Then, with lambda^2 of the module
    doc,

    .. math::

        \hat J^\dagger = \hat J^T (\hat J \hat J^T + \lambda^2 I)^{-1}

    by the adjugate, det(A + lambda^2 I) = prod(lambda_i + lambda^2);
    undamped and square it is J^{-1} = adj(J) / det(J), as accurate as the
    SVD's.  Handed to the SVD (each bound keeps the round-off near 1e-10 or
    below): 1 + cos(3 phi) < 1e-9 (lambda_1 ~ lambda_2),
    (lambda_2 - lambda_3)^2 < 1e-8 (lambda_2 + lambda_3)^2,
    lambda_2 < 1e-5 lambda_1 (rank <= 1), an undamped square J with
    sigma_3 < 1e-5 sigma_1, a normal-equation matrix with a
    condition number over 1e6 (it squares the conditioning of J), and for
    m > 3 lambda_1^2 > 1e6 lambda_2 lambda_3 (det(A) is then taken from A).
    The tests check both paths against numpy's SVD.
    """
    r0, r1, r2 = rows
    m = len(r0)
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    for u, v, w in zip(r0, r1, r2):
        a00 += u * u
        a01 += u * v
        a02 += u * w
        a11 += v * v
        a12 += v * w
        a22 += w * w
    # eigenvalues of A: A = q I + pp B, det(B) / 2 = cos(3 phi)
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    off = a01 * a01 + a02 * a02 + a12 * a12
    pp2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0
    if not pp2 > 0.0:                       # A = q I (or NaN)
        return None
    pp = math.sqrt(pp2)
    r = 0.5 * (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
               + a02 * (a01 * a12 - b11 * a02)) / (pp2 * pp)
    if not r >= _GAP_MIN - 1.0:            # lambda_1 ~ lambda_2: the root is ill-conditioned
        return None
    phi = math.acos(min(r, 1.0)) / 3.0
    l1 = q + 2.0 * pp * math.cos(phi)
    # cofactors of J (square) or of A, for det(A) and the adjugate
    if m == 3:
        c00 = r1[1] * r2[2] - r1[2] * r2[1]
        c01 = r1[2] * r2[0] - r1[0] * r2[2]
        c02 = r1[0] * r2[1] - r1[1] * r2[0]
        det_j = r0[0] * c00 + r0[1] * c01 + r0[2] * c02
        det_a = det_j * det_j
    else:
        det_a = (a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02)
                 + a02 * (a01 * a12 - a11 * a02))
    # lambda_2, lambda_3: roots of t^2 - S t + P with S = tr A - lambda_1, P = det A / lambda_1
    s23 = 3.0 * q - l1
    p23 = det_a / l1
    disc = s23 * s23 - 4.0 * p23
    if not disc >= _SPLIT_MIN * s23 * s23:
        return None
    l2 = 0.5 * (s23 + math.sqrt(disc))
    if not l2 >= _RANK2_MIN * l1:
        return None
    if m != 3 and not l1 * l1 <= _KAPPA_MAX * p23:      # det(A) from A: error ~ eps l1^3
        return None
    l3 = p23 / l2
    if l3 < 0.0:                            # round-off of a singular J
        l3 = 0.0
    s1, s2, s3 = math.sqrt(l1), math.sqrt(l2), math.sqrt(l3)
    damped = s3 < sigma_threshold
    if not damped and m == 3:
        if not s3 >= _RANK2_MIN * s1:
            return None
        # J^{-1} = adj(J) / det(J); column k of J^{-1} is (r_{k+1} x r_{k+2}) / det
        k = 1.0 / det_j
        return ([[c00 * k, (r2[1] * r0[2] - r2[2] * r0[1]) * k,
                  (r0[1] * r1[2] - r0[2] * r1[1]) * k],
                 [c01 * k, (r2[2] * r0[0] - r2[0] * r0[2]) * k,
                  (r0[2] * r1[0] - r0[0] * r1[2]) * k],
                 [c02 * k, (r2[0] * r0[1] - r2[1] * r0[0]) * k,
                  (r0[0] * r1[1] - r0[1] * r1[0]) * k]], (s1, s2, s3), False)
    lam2 = lambda_max * lambda_max * (1.0 - (s3 / sigma_threshold) ** 2) if damped else 0.0
    if not l1 + lam2 <= _KAPPA_MAX * (l3 + lam2):
        return None
    a00 += lam2
    a11 += lam2
    a22 += lam2
    # M = A + lam2 I, M^{-1} = adj(M) / det(M); det(M) from the eigenvalues (accurate)
    k = 1.0 / ((l1 + lam2) * (l2 + lam2) * (l3 + lam2))
    i00 = (a11 * a22 - a12 * a12) * k
    i01 = (a02 * a12 - a01 * a22) * k
    i02 = (a01 * a12 - a02 * a11) * k
    i11 = (a00 * a22 - a02 * a02) * k
    i12 = (a01 * a02 - a00 * a12) * k
    i22 = (a00 * a11 - a01 * a01) * k
    pinv = [[u * i00 + v * i01 + w * i02, u * i01 + v * i11 + w * i12,
             u * i02 + v * i12 + w * i22] for u, v, w in zip(r0, r1, r2)]
    return pinv, (s1, s2, s3), damped


def condition_number(singular_values):
    """Return sigma_max / sigma_min (inf when sigma_min is 0)."""
    s_min = float(singular_values[-1])
    return float(singular_values[0]) / s_min if s_min > 0.0 else math.inf


def scale_to_velocity_limit(qdot, limit, values=None):
    """
    Return (qdot scaled, scaled flag) so that max_i |qdot_i| <= limit.

    The whole vector is scaled, keeping the task-space direction (as MoveIt
    Servo does); limit (rad/s) is a scalar or per-joint (m,); values:
    qdot.tolist() if the caller has it.
    """
    if isinstance(limit, (float, int)) or np.ndim(limit) == 0:
        ratio = max(map(abs, qdot.tolist() if values is None else values)) / limit
    else:
        ratio = float(np.max(np.abs(qdot) / limit))
    if ratio > 1.0:
        return qdot / ratio, True
    return qdot, False


_F64 = np.dtype(np.float64)


def as_vector(v, n):
    """Return v as a float (n,) array (no copy when it already is one)."""
    if type(v) is np.ndarray and v.dtype is _F64 and v.shape == (n,):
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
