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
"""

import math

import numpy as np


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
               modules=True):
    """
    Return the weights after one explicit Euler step W + gain * rate (new arrays).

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
