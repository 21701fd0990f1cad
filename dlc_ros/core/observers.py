r"""
Velocity observers x_hat_l of the estimated-error modules (eq1, eq1a).

Continuous time (region variant, eq1; tracking variant eq1a uses dx and sgn):

.. math::

    \dot{\hat x}_l = \sum_k \hat W^o_{lk} \Phi_{lk}
        + k_{pl} \Delta\hat\xi_l + k_{sl}\,\mathrm{sat}(\Delta\hat x_l),
    \qquad \Delta\hat x_l = x - \hat x_l,\quad \hat x_l(0) = x(0).

Discretisation (why not explicit Euler): the region error is cubic in
dx / b with b = 1 mm, so the correction's local gain is about
3 k_pl (dx / b)^2; at dx = 1 cm, k_pl = 10 and dt = 2 ms explicit Euler
multiplies the error by about -5 per step and diverges.  The network term
is integrated explicitly and the correction implicitly (backward Euler) at
the new measurement x+:

.. math::

    e^+ + dt\,k_{pl}\,\xi(e^+) + dt\,k_{sl}\,s(e^+) = r,\qquad
    r = x^+ - \hat x - dt \sum_k \hat W^o_{lk}\Phi_{lk},\qquad
    \hat x^+ = x^+ - e^+

per axis, with s = sat (region) or sgn (tracking).  The left side is odd and
strictly increasing in e+ (slope >= 1), so the root is unique, has the sign
of r and |e+| <= |r|: the step is unconditionally stable and never
overshoots.  The tracking variant (xi(e) = e, sgn) is solved in closed form
(sgn taken set-valued at 0); the region variant piecewise by monotone
Newton iterations (see _solve_region_scalar).
"""

import math

import numpy as np

from dlc_ros.core.error_functions import region_error, saturation


def _solve_region_scalar(R, c1, c2, b, a, N, tol, max_iter=100):
    """
    Return s >= 0 with s + c1 xi(s) + c2 sat(s) = R for one R >= 0.

    h(s) = s + c1 xi(s) + c2 sat(s) - R is increasing with h(0) = -R, so
    the root lies in one of three pieces (a <= b): s >= b where h is convex
    (Newton from s = R converges monotonically from the right), a <= s < b
    where h = s + c2 - R (exact), and s < a where h is concave (Newton from
    the tangent-at-0 root converges monotonically from the left).
    """
    if R >= b + c2:
        b2, s = b * b, R
        for _ in range(max_iter):
            r2 = s * s / b2
            t = r2 - 1.0
            tn = t ** (N - 2)
            h = s + c1 * tn * t * s + c2 - R
            step = h / (1.0 + c1 * (tn * t + (N - 1) * 2.0 * r2 * tn))
            s -= step
            if step <= tol:
                break
        return max(s, b)
    if R >= a + c2:
        return R - c2
    k = 0.5 * math.pi / a
    s = R / (1.0 + c2 * k)
    for _ in range(max_iter):
        step = (s + c2 * math.sin(k * s) - R) / (1.0 + c2 * k * math.cos(k * s))
        s -= step
        if -step <= tol:
            break
    return min(s, a)


def implicit_correction(r, dt, kp, ks, variant, b, a, N):
    """
    Solve e + dt kp xi(e) + dt ks s(e) = r per element for the new error e.

    r: predicted error without correction, any shape (e.g. (n-2, p));
    variant 'region' (xi = eq17 region error, s = sat) or 'tracking'
    (xi(e) = e, s = sgn).  Returns e with r's shape.
    """
    r = np.asarray(r, dtype=float)
    c1, c2 = dt * kp, dt * ks
    if variant == 'tracking':
        return np.sign(r) * (np.maximum(np.abs(r) - c2, 0.0) / (1.0 + c1))
    values = r.ravel().tolist()
    tol = 1e-15 + 1e-13 * max(map(abs, values), default=0.0)
    out = [math.copysign(_solve_region_scalar(abs(v), c1, c2, b, a, N, tol), v) if v else 0.0
           for v in values]
    return np.array(out).reshape(r.shape)


def observer_step(x_hat, x_new, net_velocity, dt, kp, ks, variant, b, a, N):
    """
    Advance every module observer by dt (eq1 / eq1a, scheme above).

    x_hat (n-2, p) observer positions before the step; x_new (p,) the new
    measured position; net_velocity (n-2, p) = sum_k Wo_lk Phi_lk.
    Returns (x_hat_new, estimated_errors) both (n-2, p), errors = x_new - x_hat_new.
    """
    r = x_new - x_hat
    r -= dt * net_velocity
    if variant == 'tracking':
        # implicit_correction's closed form, in place: sgn(r) max(|r| - dt ks, 0) / (1 + dt kp)
        e = np.abs(r)
        e -= dt * ks
        np.maximum(e, 0.0, out=e)
        e /= 1.0 + dt * kp
        np.copysign(e, r, out=e)
    else:
        e = implicit_correction(r, dt, kp, ks, variant, b, a, N)
    return x_new - e, e


def explicit_euler_observer_step(x_hat, x_new, x_old, net_velocity, dt, kp, ks,
                                 variant, b, a, N):
    """
    Return (x_hat_new, errors) by plain explicit Euler (reference only).

    Uses the error at the start of the step, x_old - x_hat.  Kept to show
    in the tests why the controller does not use it.
    """
    e_old = x_old[None, :] - x_hat
    if variant == 'tracking':
        corr = kp * e_old + ks * np.sign(e_old)
    else:
        corr = kp * region_error(e_old, b, N) + ks * saturation(e_old, a)
    x_hat_new = x_hat + dt * (net_velocity + corr)
    return x_hat_new, x_new[None, :] - x_hat_new
