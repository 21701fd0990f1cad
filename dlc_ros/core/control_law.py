r"""
Kinematic control laws eq16 (region) and eq16a (tracking).

.. math::

    \dot q = \hat J^\dagger \dot x_d - k_p \hat J^T E - k_s \hat J^\dagger S

region (eq16): E = Delta xi (eq17, bound b, exponent N), S = sat(Delta x)
(eq19, width a); tracking (eq16a): E = Delta x, S = sgn(Delta x), with
Delta x = x - x_d.  E also drives the tracking-layer update laws
(eq25/eq261, eq25a/eq261a); S appears in no update law.

The boundary layer of tracking control (width phi of eqS2 below, m):

.. math::

    S_i = \mathrm{sat}(\Delta x_i;\ a_i = \phi)  \ \text{(eq19)}\quad (\phi > 0),
    \qquad S_i = \mathrm{sgn}(\Delta x_i)\quad (\phi = 0,\ \text{the paper})
                                                                   \qquad (eqS1)

Why: with S = sgn the robust term is a relay.  Stepped explicitly it flips
k_s J_hat^+ sgn(Delta x) every few 2 ms steps once |Delta x| is below
k_s dt, a square wave of 2 k_s |J_hat^+| in the joint command (at k_s =
0.03 m/s: 0.096 rad/s RMS change per step, docs/gains.md 0d).

Derivation (which S may change, and what the Lyapunov argument keeps).
The tracking variant's V (eq11 with eq9ab / eq10ab) has the derivative
eq122 with Delta xi -> Delta x.  Its tracking part is Delta x^T Delta xdot
(eq1112) with the closed loop of eq16a (eq20 / eq231 with Delta x):

.. math::

    \Delta\dot x = \sum_k \hat W_{nk}\hat\Phi'_{n-1,k}\Delta W_{n-1,k} z_{n-2,k}
      + \sum_k \Delta W_{nk}(\hat\Phi_{n-1,k} - \hat\Phi'_{n-1,k}\hat W_{n-1,k}
      z_{n-2,k}) - k_p \hat J\hat J^T\Delta x - k_s S + \sum_k d_{nk}.

1. The first two terms, bilinear in Delta x and the weight errors, are the
   cross terms the update laws cancel: eq25a / eq261a are built from
   E = Delta x = dP/dDelta x (eq10ab), so the weight part of V_dot removes
   Delta x^T (...) Delta W whatever S is.  S is not in them: the update
   laws stay the paper's.
2. The robust term leaves -k_s Delta x^T S, which must dominate the
   residual Delta x^T sum_k d_nk <= ||Delta x|| (C_6k + ...) (eq24, eq29,
   eq31).  sgn gives Delta x^T S = ||Delta x||_1 >= ||Delta x||.  With eqS1
   Delta x_i S_i = |Delta x_i| where |Delta x_i| >= phi (the same as sgn,
   as the paper argues for sat against sgn in region control) and
   |Delta x_i| sin(pi |Delta x_i| / (2 phi)) >= 0 inside, so
   Delta x^T S >= ||Delta x||_1 - 0.167 p phi (max over u in [0, 1] of
   u (1 - sin(pi u / 2)) is 0.167) and
   V_dot <= V_dot(sgn) + 0.167 p k_s phi: the paper's bound (eq29) outside
   the layer, so Delta x is ultimately bounded in a set of the order of
   phi instead of reaching 0 against a non-negligible approximation error
   (with d negligible, the Remark's k_s = 0 case, -k_p ||J_hat^T Delta x||^2
   still gives convergence).  Inside the layer the term is a proportional
   gain of at most k_s pi / (2 phi) per axis: with the loop's delay tau
   (a late pose) it needs k_s pi tau / (2 phi) well below 1, which bounds
   phi from below; the command then changes by about k_s pi / (2 phi)
   |J_hat^+| |Delta xdot| dt per step instead of jumps of 2 k_s |J_hat^+|.
3. The observers (eq1a) keep the paper's k_sl sgn(Delta x_hat_l).  It enters
   V_dot only as -k_sl Delta x_hat_l^T sgn(Delta x_hat_l) in the observer
   error dynamics (eq71 / eq1111 with Delta x_hat_l), a term of its own that
   cancels nothing in the tracking part, so the two need not share S; the
   observer step is implicit with sgn set-valued at 0 (observers.py: a soft
   threshold in closed form, which does not chatter), and x_hat_l reaches
   the command only through the module laws eq9a / eq10a (E_hat = Delta
   x_hat_l, no S).  (The implicit step of the plant alone, Delta x' =
   -k_s sgn(Delta x), is the layer phi = k_s dt; the arm's unknown J, its
   lag and a late pose need a wider one, chosen by measurement:
   docs/gains.md.)

The width (eqS2): within the layer the robust term is the task-space
proportional gain K = k_s pi / (2 phi) (the slope of eq19 at 0), through
J_hat^+, so it is not weakened by a small sigma(J_hat) as k_p J_hat^T is.
Sampled every dt with a late pose, such a loop limit-cycles (chatters) once
K dt is no longer small, and a pose's noise sigma reaches the command as
K sigma.  So the width is

.. math::

    \phi = \max(\phi_0,\ c\, k_s\, dt)                         \qquad (eqS2)

(``robust_boundary_layer`` phi_0, ``robust_layer_steps`` c): K dt <=
pi / (2 c) at any step length dt, c = 1 being the layer of the implicit
relay above.  With pose matching (docs/sensing.md) one step is one pose, so
a 60 Hz camera widens the layer by its period (and its latency and noise,
which come with a slow pose, need it); at 500 Hz it stays narrow.
"""

from operator import mul

import numpy as np

from dlc_ros.core.error_functions import region_error, robust_sign, saturation


def layer_width(config, dt):
    """Return phi of eqS2 (m) for a step of dt (s): max(phi_0, c k_s dt); 0 = sgn."""
    return max(config.robust_boundary_layer, config.robust_layer_steps * config.ks * dt)


def error_terms(dx, variant, bound, sat_width, exponent, boundary_layer=0.0):
    """
    Return (E, S) for error dx (..., p) and variant 'region' | 'tracking'.

    region: (Delta xi(dx; b, N), sat(dx; a)); tracking: (dx, sgn(dx)), or
    (dx, sat(dx; phi)) with the boundary layer phi = ``boundary_layer`` > 0
    (eqS1, module docstring).
    """
    if variant == 'tracking':
        return dx, robust_sign(dx, boundary_layer)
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
