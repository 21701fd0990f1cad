r"""
The compiled core step: the numpy step of the deep controller and of A0, as loops.

Each function mirrors a numpy reference of the core (named in its docstring)
with the same operations, in the same order where round-off could tell them
apart; the numpy code stays the reference to check against the paper, and
test_core_kernels checks that the two give the same StepResult (commands,
weights, observers) to about 1e-12 over hundreds of steps.

- :func:`forward`: the column networks (network.ColumnNetworks.forward; eq000,
  eq0000, eq0);
- :func:`pinv_p3`: the closed-form damped pseudo-inverse
  (safety.damped_pinv_p3);
- :func:`error_terms`: E and S of eq16 / eq16a with the potential (eq17,
  eq19, eq11, eqR1: controller.DeepJacobianController.command);
- :func:`observers`: eq1 / eq1a by the implicit step (observers.observer_step);
- :func:`input_layer`, :func:`output_layer`: one step of eq9 / eq25 and
  eq10 / eq261, explicit Euler or bounded (eqB2-eqB4; update_laws);
- :func:`raise_sigma_min`: eqP1 (controller._raise_sigma_min) for a square J;
- :func:`deep_step`, :func:`oracle_step`: the common path of
  pipeline.StepPipeline.step for DeepJacobianController and A0;
- :func:`deep_entry`, :func:`oracle_entry` (and their ``*_arrays`` forms on
  the five input vectors): what the controllers call, once per step: k_p
  from the ramp (:func:`kp_at`), the step, and (deep) its commit in place,
  on one state vector the caller keeps (:func:`state_vector`: config,
  norms, observers, two weight sets, scratch) and one output vector
  (:func:`out_layout`); they return the step's code (FELL_BACK, STEPPED,
  LEARNED) and allocate nothing.

A step the kernel cannot finish as the pipeline would (any ERROR, a J the
closed form hands to the SVD, eqP1 with m > 3) returns FELL_BACK (FALLBACK
in ``info[I_CODE]``) having changed none of the weights, norms and
observers, and the caller runs the numpy step instead
(dlc_ros.core.compiled_step).  Without numba (or with a
numba that does not import) the functions stay plain Python and
:data:`COMPILED` is False: the controllers then run numpy.
"""

import math

import numpy as np

try:
    from numba import njit as _njit
except Exception as exc:  # noqa: BLE001 - numba missing, or built for another numpy
    _njit = None
    UNAVAILABLE = f'numba does not import ({type(exc).__name__}: {exc})'
else:
    UNAVAILABLE = ''

#: True when the functions below are numba-compiled (numba imported).
COMPILED = _njit is not None


def _jit(f):
    # cache=True: compiled once per machine (next to the source, or numba's user cache
    # where that is read-only); error_model numpy: a division by 0 gives inf, no check
    if not COMPILED:
        return f
    try:
        return _njit(cache=True, error_model='numpy')(f)
    except RuntimeError:      # no writable cache directory at all: compile in each process
        return _njit(error_model='numpy')(f)


#: info[I_CODE] values.
DONE, FALLBACK = 0.0, 1.0

# Layout of the config vector (compiled_step.config_vector) ...
(C_TRACKING, C_TANH, C_KS, C_KSL, C_B, C_BL, C_A, C_AL, C_N, C_XIMAX, C_SIGTHR, C_LMAX,
 C_VMAX, C_CMDMAX, C_WMAX, C_DTMAX, C_ETA, C_PERIOD, C_BOUNDED, C_NU, C_KAPPA, C_ELIM, C_AMI,
 C_AMO, C_ATI, C_ATO, C_BMI, C_BMO, C_BTI, C_BTO, C_MODULES, C_FLOOR, C_PHI,
 C_PHISTEPS) = range(34)
# ... then the k_p schedule (pipeline.StepPipeline.kp_at), read by the fused entries ...
C_KPI, C_KPF, C_KPDUR, C_KPSTART, C_KPFINAL = range(34, 39)
# ... then eqB6's control_period T_s and exponent p (update_laws.step_length_factor) ...
C_TS, C_LSEXP = range(39, 41)
#: ... and its length.
CONFIG_SIZE = 41

# ... and of the info vector a step returns (deep_step: then the n + L new weight
# norms, then n + L flags, 1 where that array changed).
I_CODE, I_S1, I_S2, I_S3, I_DAMPED, I_SCALED, I_LEARNED = range(7)
#: Length of the info vector without the deep step's norms and flags.
INFO_SIZE = 7

# The deep step's state vector (:func:`state_vector`): the config vector, then this
# header, then the norms (N = n + L), x_hat (L, p), two weight sets (W1..Wn, Wo1..WoL,
# C order; S_CUR says which one is current) and the scratch of a step.
(S_CUR, S_NL, S_LL, S_SET, S_NORMS, S_XHAT, S_SET0, S_SCRATCH, S_HMAX, S_INP, S_M, S_P,
 S_ARRAYS) = range(CONFIG_SIZE, CONFIG_SIZE + 13)

# The closed form's hand-over bounds (safety.damped_pinv_p3).
_GAP_MIN = 1e-9
_SPLIT_MIN = 1e-8
_RANK2_MIN = 1e-5
_KAPPA_MAX = 1e6


@_jit
def _dot(a, b, n):
    """Return sum_j a[j] b[j] over j < n in four interleaved partial sums (no FP chain)."""
    s0 = s1 = s2 = s3 = 0.0
    j = 0
    while j + 4 <= n:
        s0 += a[j] * b[j]
        s1 += a[j + 1] * b[j + 1]
        s2 += a[j + 2] * b[j + 2]
        s3 += a[j + 3] * b[j + 3]
        j += 4
    while j < n:
        s0 += a[j] * b[j]
        j += 1
    return (s0 + s1) + (s2 + s3)


@_jit
def _matvec(A, z, n_out, n_in, out):
    """Write out[i] = sum_j A[i, j] z[j] (i < n_out, j < n_in), four rows at a time."""
    i = 0
    while i + 4 <= n_out:             # four independent sums share each z[j]
        s0 = s1 = s2 = s3 = 0.0
        for j in range(n_in):
            zj = z[j]
            s0 += A[i, j] * zj
            s1 += A[i + 1, j] * zj
            s2 += A[i + 2, j] * zj
            s3 += A[i + 3, j] * zj
        out[i], out[i + 1], out[i + 2], out[i + 3] = s0, s1, s2, s3
        i += 4
    while i < n_out:
        out[i] = _dot(A[i], z, n_in)
        i += 1


@_jit
def _w(st, base, i):
    """Return weight array i (W1..Wn, then Wo1..WoL) of the set at st[base:], a 3-D view."""
    o = S_ARRAYS + 4 * i
    off = base + int(st[o])
    d0, d1, d2 = int(st[o + 1]), int(st[o + 2]), int(st[o + 3])
    return st[off:off + d0 * d1 * d2].reshape((d0, d1, d2))


@_jit
def forward(st, base, n, q, tanh_act, Z, U, DZ, cols):
    """
    Evaluate every column network at q (eq000, eq0000): network.ColumnNetworks.forward.

    The n weight arrays W1..Wn of the set at st[base:] (:func:`_w`); Z, U,
    DZ (n, m, h_max): z_l, u_l, sigma'(u_l) of layer l = 1..n-1 in
    [l, k, :h_l], Z[0, k, :m] = q (z_0k = q); cols (m, p) the rows j_k^T
    (eq0: J_hat = cols^T).  sigmoid as 1 / (1 + exp(-u))
    (activations.sigmoid writes it through tanh), sigma' from the output.
    """
    m = q.shape[0]
    for k in range(m):
        for j in range(m):
            Z[0, k, j] = q[j]
    for ll in range(1, n):
        Wl = _w(st, base, ll - 1)
        h, h_in = Wl.shape[1], Wl.shape[2]
        for k in range(m):
            _matvec(Wl[k], Z[ll - 1, k], h, h_in, U[ll, k])
            for i in range(h):
                acc = U[ll, k, i]
                if tanh_act:
                    z = math.tanh(acc)
                    DZ[ll, k, i] = 1.0 - z * z
                else:
                    # the logistic function itself: one exp is cheaper than one tanh (216
                    # per step), equal to activations.sigmoid's tanh form to about 1 ulp
                    # (exp(-u) = inf gives 0, as the tanh form)
                    z = 1.0 / (1.0 + math.exp(-acc))
                    DZ[ll, k, i] = (1.0 - z) * z
                Z[ll, k, i] = z
    Wn = _w(st, base, n - 1)
    p, h_in = Wn.shape[1], Wn.shape[2]
    for k in range(m):
        _matvec(Wn[k], Z[n - 1, k], p, h_in, cols[k])


@_jit
def pinv_p3(J, sigma_threshold, lambda_max, P, sv):
    """
    Write the damped pseudo-inverse of a 3 x m J (m >= 3) to P (m, 3): safety.damped_pinv_p3.

    sv (3,) gets sigma_1 >= sigma_2 >= sigma_3.  Returns 1 (damped), 0
    (undamped) or -1 where the closed form hands over to the SVD (P, sv
    then undefined); the same formulas and bounds as the reference.
    """
    m = J.shape[1]
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    for c in range(m):
        u, v, w = J[0, c], J[1, c], J[2, c]
        a00 += u * u
        a01 += u * v
        a02 += u * w
        a11 += v * v
        a12 += v * w
        a22 += w * w
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    off = a01 * a01 + a02 * a02 + a12 * a12
    pp2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0
    if not pp2 > 0.0:
        return -1
    pp = math.sqrt(pp2)
    r = 0.5 * (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
               + a02 * (a01 * a12 - b11 * a02)) / (pp2 * pp)
    if not r >= _GAP_MIN - 1.0:
        return -1
    phi = math.acos(min(r, 1.0)) / 3.0
    l1 = q + 2.0 * pp * math.cos(phi)
    c00 = c01 = c02 = det_j = 0.0
    if m == 3:
        c00 = J[1, 1] * J[2, 2] - J[1, 2] * J[2, 1]
        c01 = J[1, 2] * J[2, 0] - J[1, 0] * J[2, 2]
        c02 = J[1, 0] * J[2, 1] - J[1, 1] * J[2, 0]
        det_j = J[0, 0] * c00 + J[0, 1] * c01 + J[0, 2] * c02
        det_a = det_j * det_j
    else:
        det_a = (a00 * (a11 * a22 - a12 * a12) - a01 * (a01 * a22 - a12 * a02)
                 + a02 * (a01 * a12 - a11 * a02))
    s23 = 3.0 * q - l1
    p23 = det_a / l1
    disc = s23 * s23 - 4.0 * p23
    if not disc >= _SPLIT_MIN * s23 * s23:
        return -1
    l2 = 0.5 * (s23 + math.sqrt(disc))
    if not l2 >= _RANK2_MIN * l1:
        return -1
    if m != 3 and not l1 * l1 <= _KAPPA_MAX * p23:
        return -1
    l3 = p23 / l2
    if l3 < 0.0:
        l3 = 0.0
    s1, s2, s3 = math.sqrt(l1), math.sqrt(l2), math.sqrt(l3)
    sv[0], sv[1], sv[2] = s1, s2, s3
    damped = s3 < sigma_threshold
    if not damped and m == 3:
        if not s3 >= _RANK2_MIN * s1:
            return -1
        k = 1.0 / det_j          # J^-1 = adj(J) / det(J)
        P[0, 0] = c00 * k
        P[0, 1] = (J[2, 1] * J[0, 2] - J[2, 2] * J[0, 1]) * k
        P[0, 2] = (J[0, 1] * J[1, 2] - J[0, 2] * J[1, 1]) * k
        P[1, 0] = c01 * k
        P[1, 1] = (J[2, 2] * J[0, 0] - J[2, 0] * J[0, 2]) * k
        P[1, 2] = (J[0, 2] * J[1, 0] - J[0, 0] * J[1, 2]) * k
        P[2, 0] = c02 * k
        P[2, 1] = (J[2, 0] * J[0, 1] - J[2, 1] * J[0, 0]) * k
        P[2, 2] = (J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]) * k
        return 0
    lam2 = 0.0
    if damped:
        lam2 = lambda_max * lambda_max * (1.0 - (s3 / sigma_threshold) ** 2.0)
    if not l1 + lam2 <= _KAPPA_MAX * (l3 + lam2):
        return -1
    a00 += lam2
    a11 += lam2
    a22 += lam2
    k = 1.0 / ((l1 + lam2) * (l2 + lam2) * (l3 + lam2))
    i00 = (a11 * a22 - a12 * a12) * k
    i01 = (a02 * a12 - a01 * a22) * k
    i02 = (a01 * a12 - a02 * a11) * k
    i11 = (a00 * a22 - a02 * a02) * k
    i12 = (a01 * a02 - a00 * a12) * k
    i22 = (a00 * a11 - a01 * a01) * k
    for c in range(m):
        u, v, w = J[0, c], J[1, c], J[2, c]
        P[c, 0] = u * i00 + v * i01 + w * i02
        P[c, 1] = u * i01 + v * i11 + w * i12
        P[c, 2] = u * i02 + v * i12 + w * i22
    return 1 if damped else 0


@_jit
def region_terms(values, b, N, xi):
    """
    Write the region error eq17 of ``values`` to xi and return the potential eq11.

    error_functions.region_terms_of_floats: xi_i = max(0, v^2 / b^2 - 1)^(N-1) v,
    P = sum_i max(0, v^2 / b^2 - 1)^N / (2 N); N a float (pow as Python's).
    """
    b2 = b * b
    pot = 0.0
    for i in range(values.shape[0]):
        v = values[i]
        t = v * v / b2 - 1.0
        if not t > 0.0:
            t = 0.0
        tn1 = t ** (N - 1.0)
        xi[i] = tn1 * v
        pot += tn1 * t
    return pot / (2.0 * N)


@_jit
def error_terms(dx, cfg, dt, E, S):
    """
    Write E, S of eq16 / eq16a for dx to E, S (p,); return the tracking potential.

    controller.DeepJacobianController.command: tracking (eq16a) E = dx,
    S = sgn(dx) or, with the boundary layer phi > 0, sat(dx; phi) (eqS1,
    phi of eqS2 for the step dt: control_law.layer_width), P = |dx|^2 / 2;
    region (eq16) E = Delta xi (eq17) clipped
    to +-xi_max where region_error_limit > 0 (eqR1), S = sat(dx) (eq19),
    P of eq11.
    """
    p = dx.shape[0]
    if cfg[C_TRACKING] != 0.0:
        pot = 0.0
        phi = max(cfg[C_PHI], cfg[C_PHISTEPS] * cfg[C_KS] * dt)          # eqS2
        k = 0.5 * np.pi / phi if phi > 0.0 else 0.0
        for i in range(p):
            v = dx[i]
            E[i] = v
            if phi > 0.0:                                            # eqS1
                S[i] = math.sin(k * min(max(v, -phi), phi))
            else:
                S[i] = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
            pot += v * v
        return 0.5 * pot
    pot = region_terms(dx, cfg[C_B], cfg[C_N], E)
    a = cfg[C_A]
    k = 0.5 * np.pi / a
    for i in range(p):
        S[i] = math.sin(k * min(max(dx[i], -a), a))
    lim = cfg[C_XIMAX]
    if lim > 0.0:                                                    # eqR1
        for i in range(p):
            E[i] = min(max(E[i], -lim), lim)
    return pot


@_jit
def _solve_region_scalar(R, c1, c2, b, a, N, tol):
    """Return s >= 0 with s + c1 xi(s) + c2 sat(s) = R: observers._solve_region_scalar."""
    if R >= b + c2:
        b2, s = b * b, R
        for _ in range(100):
            r2 = s * s / b2
            t = r2 - 1.0
            tn = t ** (N - 2.0)
            h = s + c1 * tn * t * s + c2 - R
            step = h / (1.0 + c1 * (tn * t + (N - 1.0) * 2.0 * r2 * tn))
            s -= step
            if step <= tol:
                break
        return max(s, b)
    if R >= a + c2:
        return R - c2
    k = 0.5 * math.pi / a
    s = R / (1.0 + c2 * k)
    for _ in range(100):
        step = (s + c2 * math.sin(k * s) - R) / (1.0 + c2 * k * math.cos(k * s))
        s -= step
        if -step <= tol:
            break
    return min(s, a)


@_jit
def observers(st, base, n, Z, qdot, x_hat, x, dt, kp, cfg, x_hat_new, e_hat, E_hat, pots,
              r):
    """
    Advance the module observers by dt (eq1 / eq1a): observers.observer_step.

    The network term sum_k Wo_lk Phi_lk (network.module_velocities) explicit,
    the correction implicit at the new x: tracking in closed form, region by
    the monotone Newton solve.  Writes x_hat_new, e_hat = x - x_hat_new and
    E_hat (the error term of eq9 / eq10: e_hat, or its region error eq17)
    (L, p), and the L module potentials to pots[:L].  Wo1..WoL: arrays n..n + L - 1 of
    the set at st[base:]; r (L, p) scratch.
    """
    L, p = x_hat.shape[0], x_hat.shape[1]
    m = qdot.shape[0]
    ks = cfg[C_KSL]
    c1, c2 = dt * kp, dt * ks
    big = 0.0
    for ll in range(L):
        Wl = _w(st, base, n + ll)
        h = Wl.shape[2]
        for i in range(p):
            vel = 0.0
            for k in range(m):
                vel += qdot[k] * _dot(Wl[k, i], Z[ll + 1, k], h)
            v = x[i] - x_hat[ll, i]
            v -= dt * vel
            r[ll, i] = v
            big = max(big, abs(v))
    tracking = cfg[C_TRACKING] != 0.0
    b, a, N = cfg[C_BL], cfg[C_AL], cfg[C_N]
    tol = 1e-15 + 1e-13 * big
    for ll in range(L):
        for i in range(p):
            v = r[ll, i]
            if tracking:
                e = abs(v)
                e -= dt * ks
                e = max(e, 0.0)
                e /= 1.0 + dt * kp
                e = math.copysign(e, v)
            elif v != 0.0:
                e = math.copysign(_solve_region_scalar(abs(v), c1, c2, b, a, N, tol), v)
            else:
                e = 0.0
            e_hat[ll, i] = e
            x_hat_new[ll, i] = x[i] - e
    for ll in range(L):
        if tracking:
            pot = 0.0
            for i in range(p):
                E_hat[ll, i] = e_hat[ll, i]
                pot += e_hat[ll, i] * e_hat[ll, i]
            pots[ll] = 0.5 * pot
        else:
            pots[ll] = region_terms(e_hat[ll], b, N, E_hat[ll])


@_jit
def limit_error(e, limit):
    """Scale e (p,) down to norm ``limit`` in place where longer: update_laws.limit_error."""
    sq = 0.0
    for i in range(e.shape[0]):
        sq += e[i] * e[i]
    norm = math.sqrt(sq)
    if norm > limit:
        f = min(1.0, limit / norm)
        for i in range(e.shape[0]):
            e[i] = e[i] * f


@_jit
def _normalised(c_grad, c_leak, r, kappa):
    """Return (c_grad, c_leak) / (1 + c_grad r / kappa) (eqB4); kappa = 0: unchanged."""
    if kappa > 0.0:
        s = 1.0 / (1.0 + c_grad * r / kappa)
        return c_grad * s, c_leak * s
    return c_grad, c_leak


@_jit
def _bounded_factors(c_grad, c_leak, grad_term, w_norm, limit):
    """
    Return (lam, scale) of one bounded weight step: W' = lam W + scale G (eqB2, eqB3).

    grad_term = c_grad ||G||_F (its bound), c_leak already times |e|:
    m = 1 + (grad_term + c_leak ||W||_F) / nu (eqB2), lam = exp(-c_leak / m) and
    scale = (1 - lam) / (c_leak / m) c_grad / m (eqB3; c_grad / m without leakage).
    """
    mm = 1.0 + (grad_term + c_leak * w_norm) / limit                  # eqB2
    kk = c_leak / mm
    lam = math.exp(-kk)                                               # eqB3
    return lam, (-math.expm1(-kk) / kk if kk > 0.0 else 1.0) * c_grad / mm


@_jit
def input_layer(W, W_out, z_index, Z, DZ, qdot, e, c_grad, c_leak, bounded, limit, w_norm,
                kappa, out, acc, D):
    r"""
    Write one step of eq9 / eq25 for W (m, h, h_in) to out; return False if W is unchanged.

    The gradient term G_k = d_k z_k^T, d_k = Phi'^T W_out_k^T e (Phi' from
    DZ[z_index + 1], z_k = Z[z_index, k, :h_in], q for the first layer),
    stepped as update_laws._input_step (explicit Euler: (1 - c_leak |e|) W +
    c_grad G) or, ``bounded``, as update_laws._bounded_input_step (eqB4
    normalisation, eqB2 m, eqB3 exact leakage; ||G||_F bounded by
    ||d||_F ||z||_F).  ``acc``: out += (that step) - W instead (eqP1's
    extra step on top of the laws').  e = 0 leaves W unchanged (False, out
    not written).  D (m, h_max) is scratch.
    """
    m, h, h_in = W.shape[0], W.shape[1], W.shape[2]
    p = e.shape[0]
    e_sq = 0.0
    for i in range(p):
        e_sq += e[i] * e[i]
    if e_sq == 0.0:
        return False
    e_norm = math.sqrt(e_sq)
    d_sq = 0.0
    for k in range(m):
        for j in range(h):
            back = 0.0
            for i in range(p):
                back += e[i] * W_out[k, i, j]
            d = DZ[z_index + 1, k, j] * back
            if bounded:
                d *= qdot[k]
                d_sq += d * d
            else:
                d *= c_grad * qdot[k]
            D[k, j] = d
    if bounded:
        z_sq = 0.0
        if z_index == 0:              # z_0k = q for every column: ||q||^2 once
            for j in range(h_in):
                z_sq += Z[0, 0, j] * Z[0, 0, j]
        else:
            for k in range(m):
                for j in range(h_in):
                    z_sq += Z[z_index, k, j] * Z[z_index, k, j]
        g_sq = d_sq * z_sq                                            # ||G||_F^2 (bound)
        c_grad, c_leak = _normalised(c_grad, c_leak, g_sq / e_sq, kappa)  # eqB4
        lam, scale = _bounded_factors(c_grad, c_leak * e_norm, c_grad * math.sqrt(g_sq),
                                      w_norm, limit)
        for k in range(m):
            for j in range(h):
                D[k, j] *= scale
    else:
        lam = 1.0 - c_leak * e_norm
    for k in range(m):
        z = Z[z_index, k]
        for i in range(h):
            d = D[k, i]
            w, o = W[k, i], out[k, i]
            if acc:
                for j in range(h_in):
                    o[j] += (w[j] * lam + d * z[j]) - w[j]
            else:
                for j in range(h_in):
                    o[j] = w[j] * lam + d * z[j]
    return True


@_jit
def output_layer(W_out, z_index, Z, U, DZ, qdot, e, c_grad, c_leak, bounded, limit, w_norm,
                 kappa, out, acc, D):
    r"""
    Write one step of eq10 / eq261 for W_out (m, p, h) to out; False if unchanged.

    G_k = e v_k^T with v_k = (z_k - Phi'_k u_k) qdot_k (Phi - Phi' u) of
    hidden layer z_index: update_laws._output_step (Euler) or
    _bounded_output_step (eqB4 with r = ||v||_F ||Phi||_F, eqB2, eqB3).
    ``acc`` and D as :func:`input_layer`.
    """
    m, p, h = W_out.shape[0], W_out.shape[1], W_out.shape[2]
    e_sq = 0.0
    for i in range(p):
        e_sq += e[i] * e[i]
    e_norm = math.sqrt(e_sq)
    if e_norm == 0.0:
        return False
    v_sq = 0.0
    phi_sq = 0.0
    for k in range(m):
        for j in range(h):
            z = Z[z_index, k, j]
            v = z - DZ[z_index, k, j] * U[z_index, k, j]
            v *= qdot[k]
            D[k, j] = v
            v_sq += v * v
            f = z * qdot[k]
            phi_sq += f * f
    if bounded:
        if kappa > 0.0:
            c_grad, c_leak = _normalised(c_grad, c_leak, math.sqrt(v_sq * phi_sq),
                                         kappa)                       # eqB4
        lam, scale = _bounded_factors(c_grad, c_leak * e_norm,
                                      c_grad * e_norm * math.sqrt(v_sq), w_norm, limit)
    else:
        lam = 1.0 - c_leak * e_norm
        scale = c_grad
    for k in range(m):
        dk = D[k]
        for i in range(p):
            coef = scale * e[i]
            w, o = W_out[k, i], out[k, i]
            if acc:
                for j in range(h):
                    o[j] += (w[j] * lam + coef * dk[j]) - w[j]
            else:
                for j in range(h):
                    o[j] = w[j] * lam + coef * dk[j]
    return True


@_jit
def _copy_if_new(W, out, changed, index):
    """Copy W into out unless out already holds this step's new W (changed[index])."""
    if changed[index] == 0.0:
        out[:] = W
        changed[index] = 1.0


@_jit
def _sym_null_vector(a00, a01, a02, a11, a12, a22, lam, out):
    """Write the unit eigenvector of the symmetric 3 x 3 A for its eigenvalue lam to out."""
    m00, m11, m22 = a00 - lam, a11 - lam, a22 - lam
    # the null vector of A - lam I is the longest cross product of two of its rows
    c = np.empty((3, 3))
    c[0, 0] = a01 * a12 - a02 * m11
    c[0, 1] = a02 * a01 - m00 * a12
    c[0, 2] = m00 * m11 - a01 * a01
    c[1, 0] = a01 * m22 - a02 * a12
    c[1, 1] = a02 * a02 - m00 * m22
    c[1, 2] = m00 * a12 - a01 * a02
    c[2, 0] = m11 * m22 - a12 * a12
    c[2, 1] = a12 * a02 - a01 * m22
    c[2, 2] = a01 * a12 - m11 * a02
    best, arg = -1.0, 0
    for i in range(3):
        nn = c[i, 0] * c[i, 0] + c[i, 1] * c[i, 1] + c[i, 2] * c[i, 2]
        if nn > best:
            best, arg = nn, i
    f = 1.0 / math.sqrt(best)
    for j in range(3):
        out[j] = c[arg, j] * f


@_jit
def raise_sigma_min(st, cur, nxt, n, Z, U, DZ, J, s3, gain, cfg, norms, changed, D):
    r"""
    Add eqP1's step to the tracking layers' new weights (controller._raise_sigma_min).

    dW/ds = alpha G(e = (sigma_f - sigma_min) u, qdot = v) without leakage,
    (u, sigma_min, v) the smallest singular triple of the square J (3 x 3),
    with the same weight step as the laws.  u and v are the eigenvectors of
    J J^T and J^T J for sigma_min^2 (the sign of the pair does not matter:
    G is bilinear in e and qdot), sigma_min = s3 from :func:`pinv_p3`.  The weights:
    the sets at st[cur:] (current) and st[nxt:] (new; :func:`_w`).
    """
    a = np.zeros((2, 6))
    for side in range(2):
        for c in range(3):
            if side == 0:
                u, v, w = J[0, c], J[1, c], J[2, c]
            else:
                u, v, w = J[c, 0], J[c, 1], J[c, 2]
            a[side, 0] += u * u
            a[side, 1] += u * v
            a[side, 2] += u * w
            a[side, 3] += v * v
            a[side, 4] += v * w
            a[side, 5] += w * w
    lam = s3 * s3
    uu = np.empty(3)
    vv = np.empty(3)
    _sym_null_vector(a[0, 0], a[0, 1], a[0, 2], a[0, 3], a[0, 4], a[0, 5], lam, uu)
    _sym_null_vector(a[1, 0], a[1, 1], a[1, 2], a[1, 3], a[1, 4], a[1, 5], lam, vv)
    ujv = 0.0
    for i in range(3):
        for j in range(3):
            ujv += uu[i] * J[i, j] * vv[j]
    if ujv < 0.0:
        for j in range(3):
            vv[j] = -vv[j]
    e = np.empty(3)
    for i in range(3):
        e[i] = (cfg[C_FLOOR] - s3) * uu[i]
    bounded = cfg[C_BOUNDED] != 0.0
    limit = gain * cfg[C_NU]
    kappa = cfg[C_KAPPA]
    ai, ao = gain * cfg[C_ATI], gain * cfg[C_ATO]
    if bounded and not gain > 0.0:
        return
    W2, W1, new2, new1 = _w(st, cur, n - 2), _w(st, cur, n - 1), _w(st, nxt, n - 2), \
        _w(st, nxt, n - 1)
    _copy_if_new(W2, new2, changed, n - 2)
    input_layer(W2, W1, n - 2, Z, DZ, vv, e, ai, 0.0, bounded, limit, norms[n - 2], kappa,
                new2, True, D)
    _copy_if_new(W1, new1, changed, n - 1)
    output_layer(W1, n - 1, Z, U, DZ, vv, e, ao, 0.0, bounded, limit, norms[n - 1], kappa,
                 new1, True, D)


@_jit
def _norm(a):
    """Return the Frobenius norm of a 3-D (C-order) array."""
    # eight partial sums: four left the adds' latency the bound (2.4 of the 6 us of the
    # learning part of a deep_tracking step, warm)
    flat = a.ravel()
    n = flat.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    j = 0
    while j + 8 <= n:
        s0 += flat[j] * flat[j]
        s1 += flat[j + 1] * flat[j + 1]
        s2 += flat[j + 2] * flat[j + 2]
        s3 += flat[j + 3] * flat[j + 3]
        s4 += flat[j + 4] * flat[j + 4]
        s5 += flat[j + 5] * flat[j + 5]
        s6 += flat[j + 6] * flat[j + 6]
        s7 += flat[j + 7] * flat[j + 7]
        j += 8
    while j < n:
        s0 += flat[j] * flat[j]
        j += 1
    return math.sqrt(((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7)))


@_jit
def _inputs_ok(inp, dt, t, kp):
    """Return whether the input gate passes: finite inputs, t and k_p, dt > 0."""
    total = 0.0
    for i in range(inp.shape[0]):
        total += inp[i]
    return (math.isfinite(total) and math.isfinite(t) and math.isfinite(kp)
            and math.isfinite(dt) and dt > 0.0)


@_jit
def _command_guard(qcmd, cfg, info):
    """Apply the pipeline's command guards and velocity scaling to qcmd; False: ERROR."""
    m = qcmd.shape[0]
    sq = 0.0
    big = 0.0
    for k in range(m):
        sq += qcmd[k] * qcmd[k]
        big = max(big, abs(qcmd[k]))
    cmd_norm = math.sqrt(sq)
    if not math.isfinite(cmd_norm) or cmd_norm > cfg[C_CMDMAX]:
        return False
    ratio = big / cfg[C_VMAX]                             # safety.scale_to_velocity_limit
    info[I_SCALED] = 0.0
    if ratio > 1.0:
        for k in range(m):
            qcmd[k] = qcmd[k] / ratio
        info[I_SCALED] = 1.0
    return True


@_jit
def oracle_step(inp, J, dt, t, kp, cfg, qcmd, dx, pots, info, P, sv):
    """
    Run A0's step (resolved rate qdot = J^+ (xdot_d - k_p dx) with the true J).

    pipeline.StepPipeline.step with the default command hook: input gate,
    the damped pseudo-inverse (:func:`pinv_p3`), the command and its
    guards; inp = (q, qdot, x, x_d, xdot_d) concatenated, kp the step's
    k_p (the pipeline's ramp); writes qcmd, dx, pots[0] = |dx|^2 / 2 and
    info; info[I_CODE] FALLBACK: run numpy.  P (m, 3), sv (3,): scratch.
    """
    info[I_CODE] = FALLBACK
    p, m = J.shape[0], J.shape[1]
    if not _inputs_ok(inp, dt, t, kp):
        return
    total = 0.0
    for i in range(p):
        for k in range(m):
            total += J[i, k]
    if not math.isfinite(total):
        return
    o = 2 * m
    pot = 0.0
    for i in range(p):
        dx[i] = inp[o + i] - inp[o + p + i]
        pot += dx[i] * dx[i]
    pots[0] = 0.5 * pot
    damped = pinv_p3(J, cfg[C_SIGTHR], cfg[C_LMAX], P, sv)
    if damped < 0:
        return
    for k in range(m):
        acc = 0.0
        for i in range(p):
            acc += P[k, i] * (inp[o + 2 * p + i] - kp * dx[i])
        qcmd[k] = acc
    if not _command_guard(qcmd, cfg, info):
        return
    info[I_S1], info[I_S2], info[I_S3] = sv[0], sv[1], sv[2]
    info[I_DAMPED] = float(damped)
    info[I_LEARNED] = 0.0
    info[I_CODE] = DONE


@_jit
def deep_step(inp, dt, t, kp, learning, st, qcmd, J, dx, e_hat, x_hat_new, pots, info):
    r"""
    Run one step of the deep controller (controller.DeepJacobianController in the pipeline).

    In the pipeline's order (kp: the step's k_p, from the pipeline's ramp):
    input gate and weight-norm guard, forward pass and J_hat (eq0000),
    damped pseudo-inverse, control law eq16 / eq16a, command guards and
    velocity scaling, observers eq1 / eq1a,
    then (``learning``) the update laws eq9, eq10, eq25, eq261 from the same
    pre-update weights with the learning error limit, the weight step
    (Euler, or bounded eqB2-eqB4) and eqP1, and the new weights' norm guard.
    inp = (q, qdot, x, x_d, xdot_d) concatenated; st the state vector
    (:func:`state_vector`: the config, the weights' norms, x_hat, the two
    weight sets and the scratch); outputs qcmd (m,), J (p, m), dx (p,),
    e_hat, x_hat_new (L, p), pots (L + 1,), the new weights in the other set
    where the flag is 1 (unchanged arrays are not written) and info (then
    the new norms and the flags).  info[I_CODE] FALLBACK: the
    pipeline would ERROR (or the closed form hands over): nothing is
    usable, run the numpy step.
    """
    info[I_CODE] = FALLBACK
    cfg = st
    n, L = int(st[S_NL]), int(st[S_LL])
    m = qcmd.shape[0]
    p = dx.shape[0]
    o_n = int(st[S_NORMS])
    norms = st[o_n:o_n + n + L]
    o_x = int(st[S_XHAT])
    x_hat = st[o_x:o_x + L * p].reshape((L, p))
    cur = int(st[S_SET0]) + int(st[S_CUR]) * int(st[S_SET])     # the current weight set
    nxt = int(st[S_SET0]) + (1 - int(st[S_CUR])) * int(st[S_SET])
    new_norms = info[INFO_SIZE:INFO_SIZE + n + L]
    changed = info[INFO_SIZE + n + L:INFO_SIZE + 2 * (n + L)]
    # scratch (scratch_size): forward pass, update terms, errors; written before read
    h = int(st[S_HMAX])
    o = int(st[S_SCRATCH])
    Z = st[o:o + n * m * h].reshape((n, m, h))
    o += n * m * h
    U = st[o:o + n * m * h].reshape((n, m, h))
    o += n * m * h
    DZ = st[o:o + n * m * h].reshape((n, m, h))
    o += n * m * h
    D = st[o:o + m * h].reshape((m, h))
    o += m * h
    cols = st[o:o + m * p].reshape((m, p))
    o += m * p
    P = st[o:o + m * 3].reshape((m, 3))
    o += m * 3
    sv = st[o:o + 3]
    o += 3
    E = st[o:o + p]
    o += p
    S = st[o:o + p]
    o += p
    Eh = st[o:o + L * p].reshape((L, p))
    o += L * p
    R = st[o:o + L * p].reshape((L, p))
    for i in range(n + L):
        if not norms[i] <= cfg[C_WMAX]:
            return
    if not _inputs_ok(inp, dt, t, kp):
        return
    q = inp[0:m]
    qdot = inp[m:2 * m]
    x = inp[2 * m:2 * m + p]
    o = 2 * m + p
    for i in range(p):
        dx[i] = x[i] - inp[o + i]
    dt_learn = dt if dt <= cfg[C_DTMAX] else cfg[C_DTMAX]

    # estimate J_hat (eq0000), then eq16 / eq16a on its damped pseudo-inverse
    forward(st, cur, n, q, cfg[C_TANH] != 0.0, Z, U, DZ, cols)
    total = 0.0
    for i in range(p):
        row = 0.0
        for k in range(m):
            J[i, k] = cols[k, i]
            row += cols[k, i]
        total += row
    if not math.isfinite(total):
        return
    damped = pinv_p3(J, cfg[C_SIGTHR], cfg[C_LMAX], P, sv)
    if damped < 0:
        return
    p_track = error_terms(dx, cfg, dt, E, S)
    ks = cfg[C_KS]
    o = 2 * m + 2 * p
    for k in range(m):
        v0 = inp[o] - ks * S[0]
        v1 = inp[o + 1] - ks * S[1]
        v2 = inp[o + 2] - ks * S[2]
        qcmd[k] = (P[k, 0] * v0 + P[k, 1] * v1 + P[k, 2] * v2
                   - kp * (J[0, k] * E[0] + J[1, k] * E[1] + J[2, k] * E[2]))
    if not _command_guard(qcmd, cfg, info):
        return

    # observers (eq1 / eq1a), then the laws from the same pre-update weights
    observers(st, cur, n, Z, qdot, x_hat, x, dt, kp, cfg, x_hat_new, e_hat, Eh, pots, R)
    pots[L] = p_track
    for i in range(n + L):
        changed[i] = 0.0
        new_norms[i] = norms[i]
    info[I_LEARNED] = 0.0
    if learning:
        gain = dt_learn * cfg[C_ETA] / cfg[C_PERIOD]
        if cfg[C_LSEXP] > 0.0 and dt_learn > cfg[C_TS]:                 # eqB6
            gain *= (cfg[C_TS] / dt_learn) ** cfg[C_LSEXP]
        lim = cfg[C_ELIM]
        if lim > 0.0:                                             # learning_error_limit
            for ll in range(L):
                limit_error(Eh[ll], lim)
            limit_error(E, lim)
        bounded = cfg[C_BOUNDED] != 0.0
        if gain > 0.0 or not bounded:
            limit = gain * cfg[C_NU]
            kappa = cfg[C_KAPPA]
            if cfg[C_MODULES] != 0.0:
                ai, ao = gain * cfg[C_AMI], gain * cfg[C_AMO]
                for ll in range(L):
                    Wo_l = _w(st, cur, n + ll)
                    if input_layer(_w(st, cur, ll), Wo_l, ll, Z, DZ, qdot, Eh[ll], ai,
                                   ai * cfg[C_BMI], bounded, limit, norms[ll], kappa,
                                   _w(st, nxt, ll), False, D):
                        changed[ll] = 1.0
                    if output_layer(Wo_l, ll + 1, Z, U, DZ, qdot, Eh[ll], ao,
                                    ao * cfg[C_BMO], bounded, limit, norms[n + ll], kappa,
                                    _w(st, nxt, n + ll), False, D):
                        changed[n + ll] = 1.0
            ai, ao = gain * cfg[C_ATI], gain * cfg[C_ATO]
            W_last = _w(st, cur, n - 1)
            if input_layer(_w(st, cur, n - 2), W_last, n - 2, Z, DZ, qdot, E, ai,
                           ai * cfg[C_BTI], bounded, limit, norms[n - 2], kappa,
                           _w(st, nxt, n - 2), False, D):
                changed[n - 2] = 1.0
            if output_layer(W_last, n - 1, Z, U, DZ, qdot, E, ao, ao * cfg[C_BTO],
                            bounded, limit, norms[n - 1], kappa, _w(st, nxt, n - 1), False,
                            D):
                changed[n - 1] = 1.0
        floor = cfg[C_FLOOR]
        if floor > 0.0 and sv[2] < floor:                                # eqP1
            if m != 3:
                return
            raise_sigma_min(st, cur, nxt, n, Z, U, DZ, J, sv[2], gain, cfg, norms, changed,
                            D)
        for i in range(n + L):
            if changed[i] != 0.0:
                new_norms[i] = _norm(_w(st, nxt, i))
        for i in range(n + L):
            if not new_norms[i] <= cfg[C_WMAX]:       # non-finite or over the limit
                return
        info[I_LEARNED] = 1.0
    info[I_S1], info[I_S2], info[I_S3] = sv[0], sv[1], sv[2]
    info[I_DAMPED] = float(damped)
    info[I_CODE] = DONE


# The fused entries: one call per step, on the state vector the caller keeps (the config,
# the weights, their norms and the observers, updated in place on a committed step) and
# one output vector; they return the step's code.

#: Slots after the info part of a fused entry's output vector: k_p, dt, t and the learning
#: switch (written by the entry).
O_KP, O_DT, O_T, O_LEARN = range(4)
#: What the entries return: the kernel could not finish (run the numpy step; nothing
#: committed), a step, a step that committed new weights (the other set is now current).
FELL_BACK, STEPPED, LEARNED = 0, 1, 2


@_jit
def out_layout(m, p, L, N):
    """
    Return the offsets in a fused entry's output vector, and its size.

    (head, qcmd, J, dx, e_hat, pots, x_hat_new, norms, size): the info
    vector (INFO_SIZE, then N = n + L new norms and N flags) comes first,
    head + O_KP... the scalars, then qcmd (m,), J (p, m), dx (p,), e_hat
    (L, p), pots (L + 1,), x_hat_new (L, p) and the pre-step norms (N,).
    A0 (oracle_entry) is L = N = 0.
    """
    head = INFO_SIZE + 2 * N
    o_q = head + 4
    o_J = o_q + m
    o_dx = o_J + p * m
    o_eh = o_dx + p
    o_pots = o_eh + L * p
    o_xh = o_pots + L + 1
    o_n = o_xh + L * p
    return head, o_q, o_J, o_dx, o_eh, o_pots, o_xh, o_n, o_n + N


def state_vector(shapes, num_modules, m, p):
    """
    Return a new (zero) state vector of the deep entries for weight arrays of ``shapes``.

    shapes: W1..Wn then Wo1..WoL (L = num_modules), each (m, rows, cols);
    the header (S_*) says where everything is: after the config vector
    (CONFIG_SIZE, written by the caller) and the header, the N norms, x_hat
    (L, p), weight set 0, weight set 1 (S_CUR: the current one) and the
    scratch of :func:`deep_step` (its last 2 m + 3 p: the packed inputs).
    """
    N, L = len(shapes), num_modules
    n = N - L
    sizes = [int(a) * int(b) * int(c) for a, b, c in shapes]
    h = max([m] + [int(shapes[i][1]) for i in range(n - 1)])
    o_norms = S_ARRAYS + 4 * N
    o_xhat = o_norms + N
    o_set0 = o_xhat + L * p
    o_scratch = o_set0 + 2 * sum(sizes)
    scratch = 3 * n * m * h + m * h + m * p + 3 * m + 3 + 2 * p + 2 * L * p
    st = np.zeros(o_scratch + scratch + 2 * m + 3 * p)
    st[S_NL], st[S_LL], st[S_SET], st[S_HMAX], st[S_M], st[S_P] = n, L, sum(sizes), h, m, p
    st[S_NORMS], st[S_XHAT], st[S_SET0], st[S_SCRATCH] = o_norms, o_xhat, o_set0, o_scratch
    st[S_INP] = o_scratch + scratch
    off = 0
    for i, shape in enumerate(shapes):
        st[S_ARRAYS + 4 * i:S_ARRAYS + 4 * i + 4] = (off,) + tuple(shape)
        off += sizes[i]
    return st


def oracle_state_size(m, p):
    """Return the length of A0's state vector: the config vector, then the scratch."""
    return CONFIG_SIZE + 3 * m + 3 + 2 * m + 3 * p


@_jit
def kp_at(t, cfg):
    """Return k_p at ramp-clock time t, as the pipeline computes it (error_functions.kp_ramp)."""
    t_ramp = t - cfg[C_KPSTART]
    if t_ramp < 0.0 and cfg[C_KPFINAL] != 0.0:
        return cfg[C_KPF]
    s = min(max(t_ramp / cfg[C_KPDUR], 0.0), 1.0)
    return (cfg[C_KPF] - cfg[C_KPI]) * (-2.0 * s ** 3.0 + 3.0 * s ** 2.0) + cfg[C_KPI]


@_jit
def _copy_into(dst, src):
    """Copy the C-order array src into dst (same size) element by element."""
    a = dst.reshape(dst.size)
    b = src.reshape(src.size)
    for k in range(a.shape[0]):
        a[k] = b[k]


@_jit
def deep_entry(inp, dt, t, learning, st, out):
    """
    Run :func:`deep_step` with k_p from the ramp, and commit it in place; one call per step.

    inp = (q, qdot, x, x_d, xdot_d) concatenated; dt, t and the learning
    switch of the step (written to the output vector, :func:`out_layout`);
    st the state vector (:func:`state_vector`).  A step that learned
    (LEARNED) leaves all the new weights in the other set (the unchanged
    arrays copied), which becomes the current one, and the new norms; every
    good step writes the new observers into x_hat; FELL_BACK (or inputs of
    the wrong size) writes none of the weights, norms, x_hat.
    """
    n, L = int(st[S_NL]), int(st[S_LL])
    N = n + L
    m, p = int(st[S_M]), int(st[S_P])
    head, o_q, o_J, o_dx, o_eh, o_pots, o_xh, o_n, size = out_layout(m, p, L, N)
    out[I_CODE] = FALLBACK
    if inp.shape[0] != 2 * m + 3 * p or out.shape[0] != size:
        return FELL_BACK
    out[head + O_DT] = dt
    out[head + O_T] = t
    out[head + O_LEARN] = 1.0 if learning else 0.0
    if not math.isfinite(t):
        return FELL_BACK
    kp = kp_at(t, st)
    out[head + O_KP] = kp
    s_n = int(st[S_NORMS])
    for i in range(N):
        out[o_n + i] = st[s_n + i]
    info = out[0:head]
    deep_step(inp, dt, t, kp, learning, st, out[o_q:o_J], out[o_J:o_dx].reshape((p, m)),
              out[o_dx:o_eh], out[o_eh:o_pots].reshape((L, p)), out[o_xh:o_n].reshape((L, p)),
              out[o_pots:o_xh], info)
    if info[I_CODE] != DONE:
        return FELL_BACK
    s_x = int(st[S_XHAT])
    for k in range(L * p):
        st[s_x + k] = out[o_xh + k]
    if info[I_LEARNED] == 0.0:
        return STEPPED
    # commit: the other set becomes the weights, so it gets the unchanged arrays too; and
    # all the norms
    cur = int(st[S_SET0]) + int(st[S_CUR]) * int(st[S_SET])
    nxt = int(st[S_SET0]) + (1 - int(st[S_CUR])) * int(st[S_SET])
    for i in range(N):
        if info[INFO_SIZE + N + i] == 0.0:
            _copy_into(_w(st, nxt, i), _w(st, cur, i))
        st[s_n + i] = info[INFO_SIZE + i]
    st[S_CUR] = 1.0 - st[S_CUR]
    return LEARNED


@_jit
def oracle_entry(inp, J, dt, t, st, out):
    """
    Run :func:`oracle_step` with k_p from the ramp; one call per step; return its code.

    st: the config vector, then the scratch (:func:`oracle_state_size`);
    the output vector of :func:`out_layout` with L = N = 0 (qcmd, dx, and
    pots[0] in the e_hat..x_hat_new span).
    """
    p, m = J.shape[0], J.shape[1]
    head, o_q, o_J, o_dx, o_eh, o_pots, o_xh, o_n, size = out_layout(m, p, 0, 0)
    out[I_CODE] = FALLBACK
    if (inp.shape[0] != 2 * m + 3 * p or out.shape[0] != size
            or st.shape[0] < CONFIG_SIZE + 3 * m + 3):
        return FELL_BACK
    out[head + O_DT] = dt
    out[head + O_T] = t
    out[head + O_LEARN] = 0.0
    if not math.isfinite(t):
        return FELL_BACK
    kp = kp_at(t, st)
    out[head + O_KP] = kp
    o = CONFIG_SIZE + 3 * m
    oracle_step(inp, J, dt, t, kp, st, out[o_q:o_J], out[o_dx:o_eh], out[o_pots:o_xh],
                out[0:head], st[CONFIG_SIZE:o].reshape((m, 3)), st[o:o + 3])
    return STEPPED if out[I_CODE] == DONE else FELL_BACK


@_jit
def _pack(q, qdot, x, x_d, xdot_d, m, p, inp):
    """Write (q, qdot, x, x_d, xdot_d) to inp (2 m + 3 p,); False: a wrong length."""
    if (q.shape[0] != m or qdot.shape[0] != m or x.shape[0] != p or x_d.shape[0] != p
            or xdot_d.shape[0] != p or inp.shape[0] != 2 * m + 3 * p):
        return False
    for i in range(m):
        inp[i] = q[i]
        inp[m + i] = qdot[i]
    o = 2 * m
    for i in range(p):
        inp[o + i] = x[i]
        inp[o + p + i] = x_d[i]
        inp[o + 2 * p + i] = xdot_d[i]
    return True


@_jit
def deep_entry_arrays(q, qdot, x, x_d, xdot_d, dt, t, learning, st, out):
    """:func:`deep_entry` on the five input vectors (any float64 1-D arrays) as given."""
    m, p = int(st[S_M]), int(st[S_P])
    o = int(st[S_INP])
    inp = st[o:o + 2 * m + 3 * p]
    if not _pack(q, qdot, x, x_d, xdot_d, m, p, inp):
        out[I_CODE] = FALLBACK
        return FELL_BACK
    return deep_entry(inp, dt, t, learning, st, out)


@_jit
def oracle_entry_arrays(q, qdot, x, x_d, xdot_d, J, dt, t, st, out):
    """:func:`oracle_entry` on the five input vectors and J (any float64 arrays) as given."""
    p, m = J.shape[0], J.shape[1]
    o = CONFIG_SIZE + 3 * m + 3          # after the scratch P, sv (oracle_state_size)
    if st.shape[0] < o + 2 * m + 3 * p:
        out[I_CODE] = FALLBACK
        return FELL_BACK
    inp = st[o:o + 2 * m + 3 * p]
    if not _pack(q, qdot, x, x_d, xdot_d, m, p, inp):
        out[I_CODE] = FALLBACK
        return FELL_BACK
    return oracle_entry(inp, J, dt, t, st, out)
