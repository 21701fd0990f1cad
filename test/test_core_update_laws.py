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
from dlc_ros.core.update_laws import (
    bounded_array_step, bounded_step, euler_step, input_layer_rate, weight_rates)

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


# --------------------------------------------------------------- bounded step (eqB1-eqB3)
ERRORS_M = np.logspace(-6, 0, 7)                     # 1 um .. 1 m
GAINS = (1e-2, 1.0, 1e2, 1e4)


def _all_gains(alpha, beta, **extra):
    names = ('module_input', 'module_output', 'tracking_input', 'tracking_output')
    values = {f'alpha_{n}': alpha for n in names}
    values.update({f'beta_{n}': beta for n in names})
    return ControllerConfig(**values, **extra)


def _error_terms(size, direction):
    """Return (module errors, tracking error) of norm ``size``; region-shaped if huge."""
    e = size * direction / np.linalg.norm(direction)
    return np.stack([e, -0.5 * e]), e


@pytest.mark.parametrize('variant', ['tracking', 'region'])
def test_bounded_step_leakage_never_flips_a_sign(variant):
    """With qdot = 0 every gradient term G vanishes: the step is the leakage alone."""
    from dlc_ros.core.error_functions import region_error
    net, q, _, _, _ = _setup(5)
    cache = net.forward(q)
    qdot = np.zeros(3)
    before = net.arrays()
    flipped_by_euler = 0
    for size in ERRORS_M:
        dx = size * np.array([0.6, -0.48, 0.64])
        e = dx if variant == 'tracking' else region_error(dx, 0.001, 2)
        e_mod, E = np.stack([e, 0.5 * e]), e
        for alpha in GAINS:
            for beta in (0.0, 1e-3, 1.0, 1e4):
                cfg = _all_gains(alpha, beta)
                new = bounded_step(net, cache, qdot, e_mod, E, cfg, 0.01)
                for w, w_new in zip(before, new):
                    assert np.all(np.isfinite(w_new))
                    assert np.all(np.sign(w_new) == np.sign(w)), (size, alpha, beta)
                    assert np.linalg.norm(w_new) <= np.linalg.norm(w) * (1 + 1e-12)
                euler = euler_step(net, cache, qdot, e_mod, E, cfg, 0.01)
                flipped_by_euler += any(np.any(np.sign(a) == -np.sign(w)) and np.any(w)
                                        for a, w in zip(euler, before))
    assert flipped_by_euler > 0       # the Euler step does flip signs in this grid


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_bounded_step_moves_each_layer_less_than_gain_times_limit(seed):
    """||W+ - W||_F < gain nu, so ||W+||_F < ||W||_F + gain nu (bounded_step docstring)."""
    net, q, qdot, _, _ = _setup(seed)
    rng = np.random.default_rng(seed)
    cache = net.forward(q)
    before = net.arrays()
    for size in ERRORS_M:
        e_mod, E = _error_terms(size, rng.normal(size=3))
        for alpha in GAINS:
            for beta in (0.0, 1e-3, 1.0, 1e4):
                for nu in (1e-3, 1.0, 100.0):
                    gain = 0.01
                    cfg = _all_gains(alpha, beta, weight_rate_limit=nu)
                    new = bounded_step(net, cache, 10 * qdot, e_mod, 1e4 * E, cfg, gain)
                    for w, w_new in zip(before, new):
                        assert np.all(np.isfinite(w_new))
                        step = np.linalg.norm(w_new - w)
                        assert step < gain * nu * (1 + 1e-9), (size, alpha, beta, nu)
                        assert np.linalg.norm(w_new) < np.linalg.norm(w) + gain * nu * (1 + 1e-9)


def test_bounded_step_equals_euler_to_first_order():
    """With alpha |f| << nu (m ~ 1) the bounded step is the Euler step to first order in g."""
    net, q, qdot, e_mod, E = _setup(6)
    cache = net.forward(q)
    cfg = _all_gains(1.0, 0.5, weight_rate_limit=1e6)
    for gain in (1e-3, 1e-5):
        eu = euler_step(net, cache, qdot, 1e-3 * e_mod, 1e-3 * E, cfg, gain)
        bo = bounded_step(net, cache, qdot, 1e-3 * e_mod, 1e-3 * E, cfg, gain)
        for w, a, b in zip(net.arrays(), eu, bo):
            assert np.linalg.norm(b - a) < 1e-3 * np.linalg.norm(a - w)


def test_bounded_step_integrates_the_leakage_exactly():
    """With G = 0 (qdot = 0): W+ = exp(-g a b |e| / m) W, m = 1 + a b |e| |W| / nu (eqB2, eqB3)."""
    net, q, _, e_mod, E = _setup(7)
    cache = net.forward(q)
    cfg = _all_gains(3.0, 0.7, weight_rate_limit=5.0)
    gain = 0.02
    new = bounded_step(net, cache, np.zeros(3), e_mod, E, cfg, gain)
    n = net.num_layers
    errors = list(e_mod) + [E, E]
    for w, w_new, e in zip([net.W[0], net.W[1], net.W[n - 2], net.W[n - 1]],
                           [new[0], new[1], new[n - 2], new[n - 1]], errors):
        leak = 3.0 * 0.7 * np.linalg.norm(e)
        m = 1.0 + leak * np.linalg.norm(w) / 5.0
        np.testing.assert_allclose(w_new, np.exp(-gain * leak / m) * w, rtol=1e-12)


@pytest.mark.parametrize('modules', [True, False])
def test_bounded_step_keeps_frozen_and_error_free_arrays(modules):
    net, q, qdot, e_mod, E = _setup(8)
    cache = net.forward(q)
    e_mod[1] = 0.0
    new = bounded_step(net, cache, qdot, e_mod, E, ControllerConfig(), 0.01, modules)
    n = net.num_layers
    assert new[1] is net.W[1] and new[n + 1] is net.Wo[1]       # zero error: unchanged
    assert (new[0] is net.W[0]) == (not modules)
    assert new[n - 1] is not net.W[n - 1]


def test_bounded_array_step_bound_and_exact_leakage():
    rng = np.random.default_rng(9)
    W = rng.normal(size=(3, 4, 5))
    for scale in (1e-6, 1.0, 1e6):
        G = scale * rng.normal(size=W.shape)
        for leak in (0.0, 1e-3, 1e6):
            new = bounded_array_step(W, G, leak, 0.01, 2.0)
            assert np.linalg.norm(new - W) < 0.01 * 2.0
    new = bounded_array_step(W, np.zeros_like(W), 4.0, 0.01, 2.0)
    m = 1.0 + 4.0 * np.linalg.norm(W) / 2.0
    np.testing.assert_allclose(new, np.exp(-0.04 / m) * W, rtol=1e-12)


# ------------------------------------------------- loop-gain normalisation (eqB4, eqB5)
def _loop_gains(net, q, qdot, e_mod, E, new, eps=1e-6):
    """Return e^T dy / |e|^2 of each layer's step alone (first order, finite difference)."""
    n, L = net.num_layers, net.num_modules

    def outputs(nt):
        cache = nt.forward(q)
        return nt.module_velocities(cache, qdot), cache.jacobian @ qdot

    mods0, track0 = outputs(net)
    out = {}
    layers = [(i, 'W', i, e_mod[i]) for i in range(L)] + \
        [(n + i, 'Wo', i, e_mod[i]) for i in range(L)] + \
        [(n - 2, 'W', n - 2, E), (n - 1, 'W', n - 1, E)]
    for idx, kind, j, e in layers:
        arrays = getattr(net, kind)
        old = arrays[j]
        arrays[j] = old + eps * (new[idx] - old)
        mods, track = outputs(net)
        arrays[j] = old
        dy = (track - track0) if idx in (n - 2, n - 1) else (mods[j] - mods0[j])
        out[idx] = float(e @ dy) / (eps * float(e @ e))
    return out


@pytest.mark.parametrize('seed', [0, 3])
def test_gain_limit_bounds_every_layers_loop_gain_per_step(seed):
    """eqB4: e^T dy < kappa |e|^2 per step for any alpha, speed and step; kappa 0 does not."""
    net, q, qdot, e_mod, E = _setup(seed)
    cache = net.forward(q)
    exceeded_without = 0
    for alpha in (1.0, 1e2, 1e4, 1e6):
        for speed in (0.1, 1.0, 10.0):
            for gain in (0.01, 0.08):
                for kappa in (0.05, 0.5):
                    cfg = _all_gains(alpha, 0.0, weight_rate_limit=1e12,
                                     learning_gain_limit=kappa)
                    new = bounded_step(net, cache, speed * qdot, 1e-3 * e_mod, 1e-3 * E,
                                       cfg, gain)
                    for idx, mu in _loop_gains(net, q, speed * qdot, 1e-3 * e_mod,
                                               1e-3 * E, new).items():
                        assert -1e-6 <= mu < kappa * (1 + 1e-4), (alpha, speed, gain, idx)
                cfg = _all_gains(alpha, 0.0, weight_rate_limit=1e12)
                new = bounded_step(net, cache, speed * qdot, 1e-3 * e_mod, 1e-3 * E, cfg, gain)
                mus = _loop_gains(net, q, speed * qdot, 1e-3 * e_mod, 1e-3 * E, new)
                exceeded_without += max(mus.values()) > 0.5
    assert exceeded_without > 0     # without eqB4 the grid does reach loop gains above kappa


def test_gain_limit_keeps_the_paper_law_where_the_loop_gain_is_small():
    """Where g alpha r << kappa, eqB4 leaves the step as it is (alpha' ~ alpha)."""
    net, q, qdot, e_mod, E = _setup(4)
    cache = net.forward(q)
    plain = bounded_step(net, cache, qdot, e_mod, E, _all_gains(1e-3, 0.1), 1e-3)
    limited = bounded_step(net, cache, qdot, e_mod, E,
                           _all_gains(1e-3, 0.1, learning_gain_limit=10.0), 1e-3)
    for w, a, b in zip(net.arrays(), plain, limited):
        assert np.linalg.norm(b - a) < 1e-4 * np.linalg.norm(a - w)


def test_bounded_array_step_gain_limit():
    """A5's step: <G, dW> / |e|^2 = g alpha' |G|^2 / |e|^2 < kappa (eqB4 with r = |G|^2/|e|^2)."""
    rng = np.random.default_rng(10)
    W = rng.normal(size=(3, 4, 5))
    G = rng.normal(size=W.shape)
    e_norm = 1e-3
    for alpha in (1.0, 1e3, 1e6):
        for gain in (0.01, 0.1):
            new = bounded_array_step(W, alpha * G, 0.0, gain, 1e12, 0.2, alpha, e_norm)
            mu = np.vdot(G, new - W) / e_norm ** 2
            assert 0.0 < mu < 0.2
            free = bounded_array_step(W, alpha * G, 0.0, gain, 1e12)
            np.testing.assert_allclose(np.vdot(G, free - W) / e_norm ** 2,
                                       gain * alpha * np.vdot(G, G) / e_norm ** 2, rtol=1e-4)
