r"""
Weight update laws eq9, eq10 (modules), eq25, eq261 (tracking layers).

With Phi_lk = sigma(u_lk) qdot_k, Phi'_lk = diag(sigma'(u_lk) qdot_k) and an
error vector e (p,):

.. math::

    \dot{\hat W}_{lk} = \alpha\,\Phi'^T_{lk} \hat W^{oT}_{lk} e\, z^T_{l-1,k}
        - \alpha\beta\,\|e\|\,\hat W_{lk}                  \quad (eq9, eq25)

    \dot{\hat W}^o_{lk} = \alpha^o e\,(\Phi_{lk} - \Phi'_{lk} u_{lk})^T
        - \alpha^o\beta^o \|e\|\,\hat W^o_{lk}             \quad (eq10, eq261)

(z^T W^T Phi'^T = (Phi' u)^T since Phi' is diagonal).  The same two laws
serve the modules (output = head Wo_l, e = region error of x - x_hat_l for
eq9/eq10 or x - x_hat_l itself for eq9a/eq10a) and the tracking layers
(input W_{n-1}, output W_n, e = region error of x - x_d for eq25/eq261 or
x - x_d for eq25a/eq261a).  Signs: with Delta W = W - W_hat these rates
cancel the first-order Delta W terms of Delta xi^T Delta xdot in the
Lyapunov derivative (eq122 with eq71, eq231).

Shapes, stacked over the m columns: W (m, h_l, h_{l-1}), output (m, p, h_l),
z_prev (m, h_{l-1}) or q (m,) for l = 1, z, dz, u (m, h_l), qdot (m,).

Two discrete steps integrate these laws over one control step (selected by
``weight_step``, see :data:`WEIGHT_STEPS`): :func:`euler_step` (explicit
Euler, the paper's reading) and :func:`bounded_step` (exact leakage,
normalised rate, optionally a bounded learning-loop gain per step,
eqB4; its docstring has the derivation).  :func:`step_length_factor`
(eqB6, ``learning_step_exponent``) scales the learning time of a step
longer than the control period, for either step.
"""

import math

import numpy as np

#: Discrete weight steps: ``euler`` (explicit Euler) and ``bounded`` (bounded_step).
WEIGHT_STEPS = ('euler', 'bounded')


def limit_error(e, limit):
    """
    Return e (..., p) with each row scaled down to norm ``limit`` where longer (0: e).

    ``learning_error_limit``: the update laws see at most this error.  Why: after
    a 0.15 m tool is grasped the error jumps by 150 mm and stays large for a
    while; eq9-eq261 with the full error (the leakage alpha beta |e| W and the
    gradient) collapsed J_hat (|J_hat| 0.85 -> 0.30, cond 1e4 in 1.7 s) and
    deep_tracking lost the path for good (quick circle, seed 0: 187 mm last
    lap); limited to 10 mm: 6.4 mm.  The direction of e is kept.
    """
    if not limit > 0.0:
        return e
    e = np.asarray(e, dtype=float)
    if e.ndim in (1, 2) and e.size <= 64 and not _any_row_longer(e.tolist(), limit):
        return e                      # the common case, decided in floats (same sums, bits)
    norms = np.sqrt(np.sum(e * e, axis=-1, keepdims=True))
    if not np.any(norms > limit):
        return e
    return e * np.minimum(1.0, limit / np.maximum(norms, limit))


def step_length_factor(dt, period, exponent):
    r"""
    Return the eqB6 factor min(1, (period / dt)^exponent) on a step's learning time.

    ``learning_step_exponent`` p (0: 1, every step learns for its dt).  Why:
    the learning loop.  With y = J_hat qdot, one step of the tracking laws
    moves e^T y by g alpha r |e|^2 (eqB5), so, per second, the feedforward
    error y integrates the tracking error with a gain A = alpha r g / dt
    (1/s^2; g / dt = eta / T_s is the same for every step length), while the
    control law eq16a turns that error into a rate of e.  Inside the
    boundary layer (eqS1, eqS2: phi = c k_s dt) the robust term is a
    proportional gain K = k_s pi / (2 phi) = pi / (2 c dt) and near the
    layer the error obeys, to first order,

    .. math::

        \ddot e + K \dot e + A e = \dot d                                \quad (eqB7)

    (d the true J qdot's variation along the path): K is the loop's
    proportional action and A its integral action.  With the error seen
    tau late, the integral action's phase lag at the crossover K grows with
    A / K^2, and the loop rings or diverges once A / K^2 is of order 1
    (sampled: A dt^2 and K dt are its per-step gains).  eqS2 keeps K dt
    fixed for any step length; keeping A / K^2 fixed as well needs
    A proportional to 1 / dt^2, i.e. p = 2 in

    .. math::

        g \to g\,\min\big(1, (T_s / dt)^p\big)                        \quad (eqB6)

    With p = 0 a 60 Hz pose step (dt = 8.3 T_s) runs the learning loop at
    the same A as a 500 Hz one against a K 8.3x smaller and about 15x more
    delay in seconds: an alpha that learns fast with exact sensing rings
    under the camera (docs/gains.md, top section).  The factor
    only scales the learning time of the step (every alpha, both terms of
    eqB1 and eqB2's bound with it), so the direction of every law, its
    Lyapunov argument (a positive scalar on the whole rate, as eqB2) and
    the bounds of bounded_step hold unchanged; a step shorter than T_s is
    not scaled up.  The delay the camera adds on top of its step is not
    seen by the core, so p stays a parameter, chosen on the condition grid
    (docs/gains.md, top section: p = 2 in config/experiment_tracking.yaml).
    """
    if exponent > 0.0 and dt > period:
        return (period / dt) ** exponent
    return 1.0


def learning_time(dt, c):
    """
    Return the learning time g of one weight step of dt s under ControllerConfig c.

    g = dt eta / T_s with ``eta_mode`` per_step (eta per control period T_s), dt eta
    with per_second, times eqB6's :func:`step_length_factor`: the factor of every
    update law's rate (eq9-eq261, eq9a-eq261a) in :func:`euler_step` and
    :func:`bounded_step`, for the deep controller and A5 alike.
    """
    gain = dt * c.eta / (c.control_period if c.eta_mode == 'per_step' else 1.0)
    return gain * step_length_factor(dt, c.control_period, c.learning_step_exponent)


def sigma_floor_push(J, floor):
    """
    Return (e, v) for the eqP1 barrier step of J_hat (p, m) below ``floor`` sigma_f.

    With (u, sigma_min, v) the smallest singular triple of J_hat, sigma_min =
    u^T J_hat v, so the gradient term G of eq25/eq261 with the error
    e = (sigma_f - sigma_min) u and the joint velocity v climbs sigma_min
    (controller.DeepJacobianController._raise_sigma_min, and A5).  The thin
    SVD: with more joints than task axes (a 7-joint arm) the full Vt's last
    row is a null-space direction of J_hat, not sigma_min's right vector.
    """
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    return (floor - S[-1]) * U[:, -1], Vt[-1]


def _any_row_longer(rows, limit):
    """Return whether a row of ``rows`` (a list of floats or of lists) has a norm > limit."""
    for row in (rows if rows and type(rows[0]) is list else [rows]):
        sq = 0.0
        for v in row:                 # numpy's order for a short last axis: sequential
            sq += v * v
        if math.sqrt(sq) > limit:
            return True
    return False


def input_layer_rate(W, W_out, z_prev, dz, qdot, e, alpha, beta):
    """Return dW/dt of eq9 / eq25 (shape of W) for all columns."""
    back = np.matmul(e, W_out)                    # (m, h): W_out_k^T e
    d = dz * qdot[:, None] * back                 # Phi'^T W_out^T e
    if z_prev.ndim == 1:                          # layer 1: z_0k = q for every k
        grad = d[:, :, None] * z_prev[None, None, :]
    else:
        grad = d[:, :, None] * z_prev[:, None, :]
    return alpha * (grad - (beta * np.sqrt(np.dot(e, e))) * W)


def output_layer_rate(W_out, z, dz, u, qdot, e, alpha, beta):
    """Return dWo/dt of eq10 / eq261 (shape of W_out) for all columns."""
    v = qdot[:, None] * (z - dz * u)              # Phi - Phi' u, (m, h)
    return alpha * (e[None, :, None] * v[:, None, :]
                    - (beta * np.sqrt(np.dot(e, e))) * W_out)


def weight_rates(net, cache, qdot, module_errors, tracking_error_term, gains):
    """
    Return the rates of every weight array, in ``net.layer_names()`` order.

    module_errors (n-2, p): e_l for each module; tracking_error_term (p,): E;
    gains: any object with attributes alpha_module_input, alpha_module_output,
    alpha_tracking_input, alpha_tracking_output and the matching beta_*
    (a ControllerConfig).
    All rates use the same (pre-update) weights and forward pass.
    """
    n = net.num_layers
    rates_W = [None] * n
    rates_Wo = [None] * (n - 2)
    for i in range(n - 2):                        # module l = i + 1
        e = module_errors[i]
        rates_W[i] = input_layer_rate(
            net.W[i], net.Wo[i], cache.z[i], cache.dz[i + 1], qdot, e,
            gains.alpha_module_input, gains.beta_module_input)
        rates_Wo[i] = output_layer_rate(
            net.Wo[i], cache.z[i + 1], cache.dz[i + 1], cache.u[i + 1], qdot, e,
            gains.alpha_module_output, gains.beta_module_output)
    E = tracking_error_term
    rates_W[n - 2] = input_layer_rate(
        net.W[n - 2], net.W[n - 1], cache.z[n - 2], cache.dz[n - 1], qdot, E,
        gains.alpha_tracking_input, gains.beta_tracking_input)
    rates_W[n - 1] = output_layer_rate(
        net.W[n - 1], cache.z[n - 1], cache.dz[n - 1], cache.u[n - 1], qdot, E,
        gains.alpha_tracking_output, gains.beta_tracking_output)
    return rates_W + rates_Wo


def _input_step(W, W_out, z_prev, dz, qdot, e, c_grad, c_leak):
    """Return W + c_grad Phi'^T W_out^T e z^T - c_leak ||e|| W (fused eq9 / eq25 step)."""
    e_norm = math.sqrt(e @ e)
    if e_norm == 0.0:                 # both terms vanish (region error inside its bound)
        return W
    d = dz * (e @ W_out)
    d *= (c_grad * qdot)[:, None]
    out = W * (1.0 - c_leak * e_norm)
    out += d[:, :, None] * (z_prev[None, None, :] if z_prev.ndim == 1 else z_prev[:, None, :])
    return out


def _output_step(W_out, z, dz, u, qdot, e, c_grad, c_leak):
    """Return W_out + c_grad e (Phi - Phi' u)^T - c_leak ||e|| W_out (eq10 / eq261 step)."""
    e_norm = math.sqrt(e @ e)
    if e_norm == 0.0:
        return W_out
    v = z - dz * u
    v *= qdot[:, None]
    out = W_out * (1.0 - c_leak * e_norm)
    out += (c_grad * e)[None, :, None] * v[:, None, :]
    return out


def euler_step(net, cache, qdot, module_errors, tracking_error_term, gains, gain,
               modules=True, weight_norms=None):
    """
    Return the weights after one explicit Euler step W + gain * rate (new arrays).

    weight_norms is accepted for the same call as bounded_step and unused.

    Equal to ``[w + gain * r for w, r in zip(net.arrays(), weight_rates(...))]``
    but fused (fewer passes over the weights).  Arrays that do not change
    (error exactly zero, or modules=False for the estimated-error modules
    W_1..W_{n-2}, Wo_l) are returned as the same objects.
    """
    g = gains
    n = net.num_layers
    new_W = list(net.W)
    new_Wo = list(net.Wo)
    if modules:
        ai, ao = gain * g.alpha_module_input, gain * g.alpha_module_output
        for i in range(n - 2):
            e = module_errors[i]
            new_W[i] = _input_step(net.W[i], net.Wo[i], cache.z[i], cache.dz[i + 1], qdot,
                                   e, ai, ai * g.beta_module_input)
            new_Wo[i] = _output_step(net.Wo[i], cache.z[i + 1], cache.dz[i + 1],
                                     cache.u[i + 1], qdot, e, ao, ao * g.beta_module_output)
    E = tracking_error_term
    ai, ao = gain * g.alpha_tracking_input, gain * g.alpha_tracking_output
    new_W[n - 2] = _input_step(net.W[n - 2], net.W[n - 1], cache.z[n - 2], cache.dz[n - 1],
                               qdot, E, ai, ai * g.beta_tracking_input)
    new_W[n - 1] = _output_step(net.W[n - 1], cache.z[n - 1], cache.dz[n - 1],
                                cache.u[n - 1], qdot, E, ao, ao * g.beta_tracking_output)
    return new_W + new_Wo


def _normalised(c_grad, c_leak, r, kappa):
    """Return (c_grad, c_leak) divided by 1 + c_grad r / kappa (eqB4); kappa = 0: unchanged."""
    if kappa > 0.0:
        s = 1.0 / (1.0 + c_grad * r / kappa)
        return c_grad * s, c_leak * s
    return c_grad, c_leak


def _bounded_input_step(W, W_out, z_prev, dz, qdot, e, c_grad, c_leak, limit, w_norm,
                        kappa=0.0):
    """
    Return the bounded step of eq9 / eq25, G_k = d_k z_k^T with d_k = Phi'^T W_out^T e.

    ||G||_F is taken as ||d||_F ||z||_F (>= the exact root of sum_k |d_k|^2
    |z_k|^2), which keeps the bound of bounded_step at two dot products;
    c_grad = gain alpha, c_leak = gain alpha beta, limit = gain nu,
    w_norm = ||W||_F, kappa = learning_gain_limit (eqB4; 0: off).
    """
    e_sq = e @ e
    if e_sq == 0.0:
        return W
    e_norm = math.sqrt(e_sq)
    d = dz * (e @ W_out)
    d *= qdot[:, None]
    g_sq = np.vdot(d, d) * np.vdot(z_prev, z_prev)                  # ||G||_F^2 (bound)
    c_grad, c_leak = _normalised(c_grad, c_leak, g_sq / e_sq, kappa)  # eqB4
    c_leak *= e_norm
    m = 1.0 + (c_grad * math.sqrt(g_sq) + c_leak * w_norm) / limit   # eqB2
    k = c_leak / m
    lam = math.exp(-k)                                               # eqB3
    d *= (-math.expm1(-k) / k if k > 0.0 else 1.0) * c_grad / m
    out = W * lam
    out += d[:, :, None] * (z_prev[None, None, :] if z_prev.ndim == 1 else z_prev[:, None, :])
    return out


def _bounded_output_step(W_out, z, dz, u, qdot, e, c_grad, c_leak, limit, w_norm, kappa=0.0):
    """
    Return the bounded step of eq10 / eq261, G_k = e v_k^T, ||G||_F = |e| ||v||_F.

    Its layer output y = sum_k W_out_k Phi_k is linear in W_out, so a step
    c e v^T moves e^T y by c |e|^2 sum_k v_k . Phi_k; eqB4 uses
    r = ||v||_F ||Phi||_F, which bounds it.
    """
    e_norm = math.sqrt(e @ e)
    if e_norm == 0.0:
        return W_out
    v = z - dz * u
    v *= qdot[:, None]
    v_sq = np.vdot(v, v)
    if kappa > 0.0:                   # r = |v| |Phi| >= sum_k v_k . Phi_k (Cauchy-Schwarz)
        phi = z * qdot[:, None]
        c_grad, c_leak = _normalised(c_grad, c_leak, math.sqrt(v_sq * np.vdot(phi, phi)),
                                     kappa)                            # eqB4
    c_leak *= e_norm
    m = 1.0 + (c_grad * e_norm * math.sqrt(v_sq) + c_leak * w_norm) / limit
    k = c_leak / m
    lam = math.exp(-k)
    out = W_out * lam
    out += ((-math.expm1(-k) / k if k > 0.0 else 1.0) * c_grad / m * e)[None, :, None] \
        * v[:, None, :]
    return out


def bounded_step(net, cache, qdot, module_errors, tracking_error_term, gains, gain,
                 modules=True, weight_norms=None):
    r"""
    Return the weights after one bounded step (new arrays); same call as euler_step.

    Every law eq9, eq10, eq25, eq261 (and eq9a, eq10a, eq25a, eq261a) is,
    per layer (all m columns stacked), in learning time s (one control
    step advances s by g = ``gain`` = dt eta / T_s or dt eta, see eta_mode):

    .. math::

        dW/ds = \alpha G - \alpha\beta\|e\| W                          \quad (eqB1)

    G the gradient term (eq9/eq25: Phi'^T W_out^T e z^T, eq10/eq261:
    e (Phi - Phi' u)^T), e the error of the law.  Explicit Euler,
    W+ = (1 - g a b |e|) W + g a G, breaks for large g a |e|: the leakage
    factor turns negative and flips the sign of every weight once
    g a b |e| > 1, and the gradient step grows without bound with the error
    and the gain (the region error of eq17 grows like dx^3 / b^2).

    0. Loop-gain normalisation (``learning_gain_limit`` kappa > 0; off at
       0).  Why a law that is stable for every alpha in continuous time
       fails sampled and late: G is the gradient of e^T y in W (y the
       output the law adapts: J_hat qdot for eq25/eq261, the network part of
       the observer eq1/eq1a for eq9/eq10; eq10/eq261 with Phi - Phi' u for
       Phi), so one step g alpha G moves e^T y by g alpha r |e|^2 with

       .. math::

           r = e^T \frac{\partial y}{\partial W}
               \frac{\partial y}{\partial W}^T e / \|e\|^2
             \le \|G\|_F^2 / \|e\|^2                                 \quad (eqB5)

       (eq10/eq261: r = ||v||_F ||Phi||_F, v = Phi - Phi' u).  The control
       law (eq16a: qdot = J_hat^+ xdot_d - ...) and the observers turn that
       change of y into a change of the rate of e of the same size and the
       opposite sign, so learning closes a loop e -> W -> y -> de/dt whose
       gain per control step is mu = g alpha r.  In continuous time this
       loop is the cross term that eq122 cancels, for any alpha.  Sampled
       at period T with the error d steps late it is a delayed gradient
       (LMS) loop, stable only for mu below a bound that falls with d:
       mu < 2 with no delay (NLMS), of order 1 / d with delay.  r grows
       with |qdot|^2 (every G carries qdot_k), and g with the step length:
       a fixed alpha that learns well slowly at 500 Hz exceeds the bound
       during a fast approach (alpha 1024, the lemniscate approach) or with
       60 Hz poses 30 ms late (alpha 256, the ``camera`` condition,
       g 8x larger per step).  The fix keeps the direction of eqB1 and
       divides the layer's alpha by a scalar (both terms, as eqB2):

       .. math::

           \alpha' = \alpha / (1 + g\alpha r / \kappa)
           \;\Rightarrow\; g\alpha' r < \kappa                        \quad (eqB4)

       for every speed, step length and alpha.  Where g alpha r << kappa
       (slow motion, small alpha) alpha' = alpha, the paper's law; at the
       other end g alpha' G -> kappa G |e|^2 / ||G||^2 (to eqB5's bound),
       the normalised (Kaczmarz / NLMS) step that removes at most the
       fraction kappa of e^T y's error per step.  Because g is the step's
       learning time, a longer control step gets a proportionally smaller
       alpha' once the limit is reached: the learning rate scales with the
       control period.  alpha' then enters eqB2 and eqB3 for alpha.
    1. Normalisation.  Like a normalised adaptive law, which divides the
       adaptation rate by a signal m >= 1 growing with the regressor, both
       terms of eqB1 are divided by one scalar per layer

       .. math::

           m = 1 + \alpha(\|G\|_F + \beta\|e\|\,\|W\|_F)/\nu           \quad (eqB2)

       (nu = ``weight_rate_limit``).  The direction of eqB1 is kept; m ~ 1
       while alpha |G| and alpha beta |e| |W| are << nu, so small errors see
       the paper's law unchanged; by the triangle inequality
       ||eqB1 / m||_F < nu for every error and gain.
    2. Exact leakage.  With e, G and m frozen over the step, eqB1 / m is
       linear in W, dW/ds = alpha G / m - gamma W with gamma = a b |e| / m;
       its exact solution over s in [0, g] (exponential Euler) is

       .. math::

           W^+ = \lambda W + \varphi\, g\alpha G / m,\quad
           \lambda = e^{-g\gamma} \in (0, 1],\quad
           \varphi = (1 - \lambda) / (g\gamma) \in (0, 1]              \quad (eqB3)

       so the leakage scales W by a factor in (0, 1] and never flips a
       sign.  To first order in g, eqB3 is the Euler step of eqB1 / m,
       hence of eqB1 itself where m ~ 1.

    Bounds (per layer, any error, any alpha >= 0, beta >= 0; with eqB4
    also e^T dy < kappa |e|^2 per step to first order):
    ||W+ - W||_F <= (1 - lam) ||W|| + phi g a ||G|| / m
    <= g a (||G|| + b |e| ||W||) / m < g nu, hence
    **||W+||_F < ||W||_F + gain * weight_rate_limit**.  For beta |e| > 0,
    W+ = lam W + (1 - lam) W* with W* = G / (beta |e|) (the rest point of
    eqB1), so also ||W+||_F <= max(||W||_F, ||W*||_F).
    weight_norms: the Frobenius norms of ``net.arrays()`` if the caller has
    them (the controller's divergence guard does), else computed here.
    Unchanged arrays (zero error, modules=False, gain 0) are returned as
    the same objects.
    """
    g = gains
    n = net.num_layers
    new_W = list(net.W)
    new_Wo = list(net.Wo)
    if gain <= 0.0:
        return new_W + new_Wo
    limit = gain * g.weight_rate_limit
    kappa = g.learning_gain_limit                                    # eqB4 (0: off)
    norms = weight_norms if weight_norms is not None else \
        [math.sqrt(np.vdot(a, a)) for a in net.arrays()]
    if modules:
        ai, ao = gain * g.alpha_module_input, gain * g.alpha_module_output
        for i in range(n - 2):
            e = module_errors[i]
            new_W[i] = _bounded_input_step(net.W[i], net.Wo[i], cache.z[i], cache.dz[i + 1],
                                           qdot, e, ai, ai * g.beta_module_input, limit,
                                           norms[i], kappa)
            new_Wo[i] = _bounded_output_step(net.Wo[i], cache.z[i + 1], cache.dz[i + 1],
                                             cache.u[i + 1], qdot, e, ao,
                                             ao * g.beta_module_output, limit, norms[n + i],
                                             kappa)
    E = tracking_error_term
    ai, ao = gain * g.alpha_tracking_input, gain * g.alpha_tracking_output
    new_W[n - 2] = _bounded_input_step(net.W[n - 2], net.W[n - 1], cache.z[n - 2],
                                       cache.dz[n - 1], qdot, E, ai,
                                       ai * g.beta_tracking_input, limit, norms[n - 2], kappa)
    new_W[n - 1] = _bounded_output_step(net.W[n - 1], cache.z[n - 1], cache.dz[n - 1],
                                        cache.u[n - 1], qdot, E, ao,
                                        ao * g.beta_tracking_output, limit, norms[n - 1],
                                        kappa)
    return new_W + new_Wo


def bounded_array_step(W, grad_rate, leak_rate, gain, nu, kappa=0.0, alpha=0.0, e_norm=0.0):
    """
    Return one bounded step (eqB2-eqB4) of dW/ds = grad_rate - leak_rate W.

    For a law given as arrays (e.g. A5's back-propagated layers): grad_rate
    = alpha G (shape of W), leak_rate = alpha beta |e| >= 0, gain = the step's
    learning time g, nu = weight_rate_limit.  kappa > 0 (learning_gain_limit)
    with alpha > 0 and e_norm = |e| > 0 applies eqB4 with r = |G|^2 / |e|^2.
    Same bounds as bounded_step.
    """
    if gain <= 0.0:
        return W
    g_sq = np.vdot(grad_rate, grad_rate)
    if kappa > 0.0 and alpha > 0.0 and e_norm > 0.0:
        s = 1.0 / (1.0 + gain * g_sq / (alpha * e_norm * e_norm * kappa))  # eqB4: g a r / kappa
        grad_rate = grad_rate * s
        leak_rate *= s
        g_sq *= s * s
    m = 1.0 + (math.sqrt(g_sq) + leak_rate * math.sqrt(np.vdot(W, W))) / nu
    k = gain * leak_rate / m
    lam = math.exp(-k)
    phi = -math.expm1(-k) / k if k > 0.0 else 1.0
    return lam * W + (phi * gain / m) * grad_rate


#: weight_step value -> step function (same signature).
STEP_FUNCTIONS = {'euler': euler_step, 'bounded': bounded_step}
