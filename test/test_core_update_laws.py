"""
Update laws eq9/eq10 (modules) and eq25/eq261 (tracking layers).

The gradient parts are checked against finite differences of the scalar
e^T y(W) where y is the output the law adapts (module l: sum_k Wo_lk Phi_lk,
tracking layers: J_hat(q) qdot), through the whole stacked network, so a
wrong sign, transpose or layer index fails.
"""

import numpy as np
import pytest

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.network import ColumnNetworks
from dlc_ros.core.update_laws import euler_step, input_layer_rate, weight_rates

NO_LEAK = ControllerConfig(beta_module_input=0.0, beta_module_output=0.0,
                           beta_tracking_input=0.0, beta_tracking_output=0.0)


def _setup(seed=0, hidden=(24, 24, 24)):
    net = ColumnNetworks(3, 3, hidden, seed=seed)
    rng = np.random.default_rng(seed)
    q, qdot = rng.uniform(-2, 2, 3), rng.normal(size=3)
    L = net.num_modules
    return net, q, qdot, rng.normal(size=(L, 3)), rng.normal(size=3)


def _fd_grad(net, array_index, f, h=1e-6):
    """Central-difference gradient of f(net) w.r.t. net.arrays()[array_index]."""
    arrays = net.arrays()
    W = arrays[array_index]
    g = np.zeros_like(W)
    for idx in np.ndindex(W.shape):
        old = W[idx]
        W[idx] = old + h
        fp = f(net)
        W[idx] = old - h
        fm = f(net)
        W[idx] = old
        g[idx] = (fp - fm) / (2 * h)
    return g


@pytest.mark.parametrize('hidden', [(6, 5, 4), (4, 3)])
def test_rates_shapes_and_gradients_match_finite_differences(hidden):
    net, q, qdot, e_mod, E = _setup(1, hidden)
    cache = net.forward(q)
    rates = weight_rates(net, cache, qdot, e_mod, E, NO_LEAK)
    names = net.layer_names()
    n, L = net.num_layers, net.num_modules
    assert [r.shape for r in rates] == [a.shape for a in net.arrays()]
    for i in range(L):                       # modules: eq9 and eq10 (gradient parts)
        def module_out(nt, i=i):
            return e_mod[i] @ nt.module_velocities(nt.forward(q), qdot)[i]
        fd_in = _fd_grad(net, i, module_out)
        np.testing.assert_allclose(rates[i], fd_in, rtol=1e-5, atol=1e-8, err_msg=names[i])
        fd_out = _fd_grad(net, n + i, module_out)
        # eq10 = e Phi^T - e (Phi' u)^T; the first term is the gradient.
        correction = np.einsum('p,kh->kph', e_mod[i],
                               qdot[:, None] * cache.dz[i + 1] * cache.u[i + 1])
        np.testing.assert_allclose(rates[n + i] + correction, fd_out, rtol=1e-5, atol=1e-8,
                                   err_msg=names[n + i])

    def tracking_out(nt):
        return E @ (nt.jacobian(q) @ qdot)
    fd_hidden = _fd_grad(net, n - 2, tracking_out)                   # eq25
    np.testing.assert_allclose(rates[n - 2], fd_hidden, rtol=1e-5, atol=1e-8)
    fd_out = _fd_grad(net, n - 1, tracking_out)                      # eq261
    correction = np.einsum('p,kh->kph', E, qdot[:, None] * cache.dz[n - 1] * cache.u[n - 1])
    np.testing.assert_allclose(rates[n - 1] + correction, fd_out, rtol=1e-5, atol=1e-8)


def test_output_law_correction_term_is_the_linearisation_intercept():
    """Phi(u) - Phi'(u) u: the part of Phi not explained by its tangent at 0 (eq71)."""
    net, q, qdot, e_mod, E = _setup(2)
    cache = net.forward(q)
    u, z = cache.u[3], cache.z[3]
    h = 1e-6
    dphi = (net.sigma(u + h) - net.sigma(u - h)) / (2 * h) * qdot[:, None]
    rates = weight_rates(net, cache, qdot, e_mod, E, NO_LEAK)
    expected = np.einsum('p,kh->kph', E, z * qdot[:, None] - dphi * u)
    np.testing.assert_allclose(rates[3], expected, rtol=1e-6, atol=1e-9)


def test_leakage_term():
    net, q, qdot, e_mod, E = _setup(3)
    cache = net.forward(q)
    W, W_out = net.W[2], net.W[3]
    r0 = input_layer_rate(W, W_out, cache.z[2], cache.dz[3], qdot, E, 2.0, 0.0)
    r1 = input_layer_rate(W, W_out, cache.z[2], cache.dz[3], qdot, E, 2.0, 0.5)
    np.testing.assert_allclose(r1 - r0, -2.0 * 0.5 * np.linalg.norm(E) * W, rtol=1e-12)


@pytest.mark.parametrize('modules', [True, False])
def test_fused_euler_step_equals_weights_plus_gain_times_rates(modules):
    net, q, qdot, e_mod, E = _setup(4)
    cfg = ControllerConfig(alpha_module_input=0.7, alpha_module_output=1.3,
                           alpha_tracking_input=0.9, alpha_tracking_output=1.1,
                           beta_module_input=0.2, beta_module_output=0.4,
                           beta_tracking_input=0.6, beta_tracking_output=0.8)
    cache = net.forward(q)
    rates = weight_rates(net, cache, qdot, e_mod, E, cfg)
    new = euler_step(net, cache, qdot, e_mod, E, cfg, 0.01, modules)
    n, L = net.num_layers, net.num_modules
    frozen = set(range(L)) | set(range(n, n + L)) if not modules else set()
    for i, (w, r, w_new) in enumerate(zip(net.arrays(), rates, new)):
        expected = w if i in frozen else w + 0.01 * r
        np.testing.assert_allclose(w_new, expected, rtol=1e-12, atol=1e-15)
