"""Weights file (.npz, versioned): round trip and refusal of files that do not fit."""

import numpy as np
import pytest

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.network import ColumnNetworks
from dlc_ros.core.weights_io import FORMAT, read_weights, save_weights, WeightsFileError

Q = np.array([0.4, -1.0, 1.1])


def test_round_trip_gives_the_same_jacobian(tmp_path):
    a = DeepJacobianController(ControllerConfig(init_seed=1))
    b = DeepJacobianController(ControllerConfig(init_seed=2))
    assert not np.allclose(a.jacobian(Q), b.jacobian(Q))
    path = a.save(tmp_path / 'w.npz', metadata={'note': 'test'})
    meta = b.load(path)
    assert meta['note'] == 'test' and meta['variant'] == 'region'
    np.testing.assert_array_equal(a.jacobian(Q), b.jacobian(Q))
    for x, y in zip(a.network.arrays(), b.network.arrays()):
        np.testing.assert_array_equal(x, y)
    header, _ = read_weights(path)
    assert header['hidden_sizes'] == (24, 24, 24) and header['activation'] == 'sigmoid'


def _expect_refusal(ctrl, path, match):
    before = [w.copy() for w in ctrl.network.arrays()]
    with pytest.raises(WeightsFileError, match=match):
        ctrl.load(path)
    assert all(np.array_equal(x, y) for x, y in zip(before, ctrl.network.arrays()))


def test_wrong_structure_is_refused_and_weights_kept(tmp_path):
    ctrl = DeepJacobianController()
    small = tmp_path / 'small.npz'
    save_weights(small, ColumnNetworks(3, 3, (8, 8)))
    _expect_refusal(ctrl, small, 'hidden_sizes')
    tanh = tmp_path / 'tanh.npz'
    save_weights(tanh, ColumnNetworks(3, 3, activation='tanh'))
    _expect_refusal(ctrl, tanh, 'activation')


def _rewrite(src, dst, **changes):
    with np.load(src) as f:
        data = {k: f[k] for k in f.files}
    data.update(changes)
    np.savez(dst, **data)
    return dst


def test_wrong_version_format_shape_or_values_are_refused(tmp_path):
    ctrl = DeepJacobianController()
    good = ctrl.save(tmp_path / 'good.npz')
    cases = [
        (dict(version=np.array(2)), 'version 2'),
        (dict(format=np.array('something.else')), 'format'),
        (dict(W2=np.zeros((3, 24, 23))), 'W2 has shape'),
        (dict(W3=np.full((3, 24, 24), np.nan)), 'non-finite'),
    ]
    for i, (changes, match) in enumerate(cases):
        _expect_refusal(ctrl, _rewrite(good, tmp_path / f'bad{i}.npz', **changes), match)
    junk = tmp_path / 'junk.npz'
    junk.write_bytes(b'\x00garbage')
    _expect_refusal(ctrl, junk, 'not a readable')
    _expect_refusal(ctrl, tmp_path / 'missing.npz', 'not a readable')
    assert FORMAT in str(np.load(good)['format'])


def test_load_clears_a_latched_fault(tmp_path):
    ctrl = DeepJacobianController(ControllerConfig(command_norm_limit=1e-6))
    path = ctrl.save(tmp_path / 'w.npz')
    x = np.zeros(3)
    res = ctrl.step(Q, np.zeros(3), x + 0.01, x, np.zeros(3), 0.002, 0.0)
    assert res.status == 'ERROR' and ctrl.fault
    ctrl.load(path)
    assert not ctrl.fault
