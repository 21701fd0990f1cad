"""Column networks (eq000, eq0000, eq0, eq2) against unvectorised references."""

import numpy as np
import pytest

from dlc_ros.core.activations import get_activation
from dlc_ros.core.network import ColumnNetworks


def _reference_columns(net, q):
    """Evaluate each column network with plain loops (eq000 as written)."""
    sigma, _ = get_activation(net.activation)
    cols, zs = [], []
    for k in range(net.num_joints):
        z = q
        zk = [q]
        for W in net.W[:-1]:
            z = sigma(W[k] @ z)
            zk.append(z)
        cols.append(net.W[-1][k] @ z)
        zs.append(zk)
    return np.array(cols).T, zs


@pytest.mark.parametrize('activation', ['sigmoid', 'tanh'])
@pytest.mark.parametrize('hidden', [(24, 24, 24), (5, 7), (6,)])
def test_jacobian_matches_loop_reference(activation, hidden):
    net = ColumnNetworks(3, 2, hidden, activation, seed=4)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-np.pi, np.pi, 3)
        J_ref, _ = _reference_columns(net, q)
        J = net.jacobian(q)
        assert J.shape == (2, 3)
        np.testing.assert_allclose(J, J_ref, rtol=1e-12, atol=1e-14)


def test_shapes_and_module_count():
    net = ColumnNetworks(3, 3, (24, 24, 24))
    assert net.num_layers == 4 and net.num_modules == 2
    assert net.expected_shapes() == {
        'W1': (3, 24, 3), 'W2': (3, 24, 24), 'W3': (3, 24, 24), 'W4': (3, 3, 24),
        'Wo1': (3, 3, 24), 'Wo2': (3, 3, 24)}
    cache = net.forward(np.zeros(3))
    assert [z.shape for z in cache.z] == [(3,), (3, 24), (3, 24), (3, 24)]


@pytest.mark.parametrize('activation', ['sigmoid', 'tanh'])
def test_phi_prime_matches_finite_differences(activation):
    """Check sigma'(u) (cache.dz), so Phi'_lk = diag(dz_lk qdot_k) (after eq10), by FD."""
    net = ColumnNetworks(3, 3, (24, 24, 24), activation, seed=1)
    sigma, _ = get_activation(activation)
    rng = np.random.default_rng(2)
    q, qdot = rng.uniform(-2, 2, 3), rng.normal(size=3)
    cache = net.forward(q)
    h = 1e-6
    for layer in (1, 2, 3):
        u = cache.u[layer]
        phi = lambda v: sigma(v) * qdot[:, None]                        # noqa: E731
        fd = (phi(u + h) - phi(u - h)) / (2 * h)
        np.testing.assert_allclose(cache.dz[layer] * qdot[:, None], fd, rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(sigma(u), cache.z[layer], rtol=1e-14)


def test_module_velocities_match_sum_over_columns():
    """Sum_k Wo_lk Phi_lk with Phi_lk = sigma(W_lk z_{l-1,k}) qdot_k (eq1, eq2)."""
    net = ColumnNetworks(3, 3, (24, 24, 24), seed=5)
    q, qdot = np.array([0.2, -0.4, 0.9]), np.array([0.3, -0.1, 0.2])
    cache = net.forward(q)
    _, zs = _reference_columns(net, q)
    v = net.module_velocities(cache, qdot)
    for i in range(net.num_modules):
        ref = sum(net.Wo[i][k] @ (zs[k][i + 1] * qdot[k]) for k in range(3))
        np.testing.assert_allclose(v[i], ref, rtol=1e-12)


def test_seeded_initialisation_is_reproducible_and_set_weights_checks_shapes():
    a, b = ColumnNetworks(3, 3, seed=7), ColumnNetworks(3, 3, seed=7)
    c = ColumnNetworks(3, 3, seed=8)
    assert all(np.array_equal(x, y) for x, y in zip(a.arrays(), b.arrays()))
    assert not np.array_equal(a.W[0], c.W[0])
    w = a.get_weights()
    w['W2'] = w['W2'][:, :5]
    with pytest.raises(ValueError, match='W2 has shape'):
        c.set_weights(w)
