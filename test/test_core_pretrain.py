"""Offline pre-training (Section 4): gradients, loss decrease, reproducibility, files."""

import numpy as np
import pytest

import core_support as cs
from dlc_ros.core.dataset import (DatasetFileError, dataset_from_time_series, load_dataset,
                                  make_dataset, save_dataset)
from dlc_ros.core.network import ColumnNetworks
from dlc_ros.core.pretrain import fit_module_heads, loss, loss_and_gradients, pretrain
from dlc_ros.robots import ur5e


def _teacher_dataset(S=300, seed=0):
    teacher = cs.teacher_network()
    rng = np.random.default_rng(seed)
    q = cs.Q0 + rng.uniform(-0.3, 0.3, (S, 3))
    qdot = rng.normal(0.0, 0.2, (S, 3))
    xdot = np.array([teacher.jacobian(qs) @ v for qs, v in zip(q, qdot)])
    return make_dataset(q, qdot, xdot)


def test_gradients_match_finite_differences():
    net = ColumnNetworks(3, 3, (5, 4, 3), seed=2)
    ds = _teacher_dataset(20)
    _, grads = loss_and_gradients(net, ds.q, ds.qdot, ds.xdot)
    h = 1e-6
    for W, g in zip(net.W, grads):
        assert g.shape == W.shape
        fd = np.zeros_like(W)
        for idx in np.ndindex(W.shape):
            old = W[idx]
            W[idx] = old + h
            lp = loss(net, ds)
            W[idx] = old - h
            lm = loss(net, ds)
            W[idx] = old
            fd[idx] = (lp - lm) / (2 * h)
        np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-10)


def test_pretraining_reduces_loss_fits_heads_and_is_reproducible():
    ds = _teacher_dataset()
    progress = []
    nets = [ColumnNetworks(3, 3, seed=11) for _ in range(2)]
    res = pretrain(nets[0], ds, epochs=150, seed=5, batch_size=64,
                   callback=lambda e, v: progress.append((e, v)))
    res2 = pretrain(nets[1], ds, epochs=150, seed=5, batch_size=64)
    print(f'pretrain loss {res.initial_loss:.4g} -> {res.final_loss:.4g}, '
          f'heads {res.head_losses}')
    assert [e for e, _ in progress] == list(range(150))
    assert res.final_loss < 0.05 * res.initial_loss
    assert all(h < 0.1 * res.initial_loss for h in res.head_losses)
    assert res.losses == res2.losses
    assert all(np.array_equal(a, b) for a, b in zip(nets[0].arrays(), nets[1].arrays()))
    other = ColumnNetworks(3, 3, seed=11)
    res3 = pretrain(other, ds, epochs=150, seed=6, batch_size=64)
    assert res3.losses != res.losses


def test_head_fit_is_least_squares_optimal():
    net = ColumnNetworks(3, 3, seed=1)
    ds = _teacher_dataset(200)
    base = fit_module_heads(net, ds, ridge=1e-12)
    rng = np.random.default_rng(0)
    for i in range(net.num_modules):
        Wo = net.Wo[i].copy()
        net.Wo[i] = Wo + 1e-3 * rng.normal(size=Wo.shape)
        pred = np.array([net.module_velocities(net.forward(q), v)[i]
                         for q, v in zip(ds.q, ds.qdot)])
        perturbed = float(np.mean(np.sum((pred - ds.xdot) ** 2, axis=1)))
        assert perturbed >= base[i]
        net.Wo[i] = Wo


@pytest.mark.slow
def test_pretraining_on_ur5e_data_near_home_learns_the_jacobian_there():
    """Realistic plant: the UR5e position Jacobian of joints 1-3, wrists at HOME_Q."""
    rng = np.random.default_rng(3)
    S = 400
    q = ur5e.HOME_Q[:3] + rng.uniform(-0.2, 0.2, (S, 3))
    qdot = rng.normal(0.0, 0.2, (S, 3))

    def jac(q3):
        return ur5e.position_jacobian(np.concatenate([q3, ur5e.HOME_Q[3:]]))[:, :3]
    ds = make_dataset(q, qdot, np.array([jac(a) @ b for a, b in zip(q, qdot)]))
    net = ColumnNetworks(3, 3, seed=0)
    res = pretrain(net, ds, epochs=300, learning_rate=3e-3, batch_size=100, seed=0)
    J_err = np.linalg.norm(net.jacobian(ur5e.HOME_Q[:3]) - jac(ur5e.HOME_Q[:3]))
    print(f'UR5e pretrain loss {res.initial_loss:.4g} -> {res.final_loss:.4g}, '
          f'|J_hat - J| at home {J_err:.4g}')
    assert res.final_loss < 0.02 * res.initial_loss
    assert J_err < 0.1 * np.linalg.norm(jac(ur5e.HOME_Q[:3]))


def test_dataset_from_time_series_and_round_trip(tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    q = np.stack([np.sin(t), t ** 2, np.cos(t)], axis=1)
    x = np.stack([2 * t, np.sin(t), t], axis=1)
    ds = dataset_from_time_series(t, q, x)
    assert ds.q.shape == (99, 3)
    np.testing.assert_allclose(ds.qdot[:, 1], 2 * t[1:-1], atol=1e-9)
    np.testing.assert_allclose(ds.xdot[:, 1], np.cos(t[1:-1]), atol=1e-4)
    path = save_dataset(tmp_path / 'data.npz', ds, {'source': 'test'})
    back, meta = load_dataset(path)
    assert meta == {'source': 'test'}
    assert all(np.array_equal(a, b) for a, b in zip(ds, back))


def test_bad_datasets_are_refused(tmp_path):
    with pytest.raises(DatasetFileError, match='inconsistent'):
        make_dataset(np.zeros((5, 3)), np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(DatasetFileError, match='non-finite'):
        make_dataset(np.zeros((5, 3)), np.full((5, 3), np.nan), np.zeros((5, 3)))
    bad = tmp_path / 'bad.npz'
    np.savez(bad, format=np.array('dlc_ros.jacobian_dataset'), version=np.array(7),
             q=np.zeros((2, 3)), qdot=np.zeros((2, 3)), xdot=np.zeros((2, 3)))
    with pytest.raises(DatasetFileError, match='version 7'):
        load_dataset(bad)
    junk = tmp_path / 'junk.npz'
    junk.write_text('not a zip')
    with pytest.raises(DatasetFileError, match='not a readable'):
        load_dataset(junk)
