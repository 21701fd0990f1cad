"""The ``pretrain`` executable and its data collection from the MuJoCo core."""

import numpy as np
import pytest

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.dataset import load_dataset
from dlc_ros.core.weights_io import read_weights, WeightsFileError
from dlc_ros.tools import collect, pretrain_cli
from dlc_ros.robots.ur5e import HOME_Q, position_jacobian


def test_help_exits_zero(capsys):
    with pytest.raises(SystemExit) as exc:
        pretrain_cli.main(['--help'])
    assert exc.value.code == 0
    assert '--output' in capsys.readouterr().out


def test_collected_data_stay_near_home_and_follow_the_true_jacobian():
    ds, info = collect.collect(samples=400, box=0.2, seed=3, duration=8.0)
    assert ds.q.shape == (400, 3) and ds.xdot.shape == (400, 3)
    # the servo follows the reference closely: a small margin over the box
    assert np.all(np.abs(ds.q - HOME_Q[:3]) < 0.2 + 0.02)
    assert np.all(np.array(info['qdot_rms']) > 0.05)  # the joints really move
    # finite differences of the measured pose agree with J(q) qdot (wrists still)
    pred = np.array([position_jacobian(np.concatenate([q, HOME_Q[3:]]))[:, :3] @ qd
                     for q, qd in zip(ds.q, ds.qdot)])
    rel = np.linalg.norm(pred - ds.xdot) / np.linalg.norm(ds.xdot)
    print(f'relative mismatch of the finite-difference xdot: {rel:.2e}')
    assert rel < 1e-2


def test_collection_is_reproducible():
    a, _ = collect.collect(samples=50, box=0.1, seed=5, duration=3.0)
    b, _ = collect.collect(samples=50, box=0.1, seed=5, duration=3.0)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.xdot, b.xdot)


def test_lemniscate_configurations_reach_the_path():
    from dlc_ros.robots.ur5e import tool0_position
    from dlc_ros.trajectory import shapes
    qs = collect.lemniscate_configurations(count=8)
    x, _ = shapes.lemniscate(np.linspace(0.0, shapes.PAPER_PERIOD, 8, endpoint=False))
    got = np.array([tool0_position(np.concatenate([q, HOME_Q[3:]])) for q in qs])
    assert np.max(np.linalg.norm(got - x, axis=1)) < 1e-6


def test_small_run_writes_weights_the_controller_loads(tmp_path, capsys):
    out, data = tmp_path / 'w.npz', tmp_path / 'd.npz'
    rc = pretrain_cli.main(['--output', str(out), '--samples', '300', '--epochs', '4',
                            '--seed', '1', '--dataset-out', str(data)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert 'epoch    4/4' in text and 'weight norms' in text and 'home' in text
    header, _ = read_weights(out)
    cfg = ControllerConfig()
    assert header['hidden_sizes'] == tuple(cfg.hidden_sizes)
    assert header['activation'] == cfg.activation
    ctrl = DeepJacobianController(cfg)
    meta = ctrl.load(out)
    assert meta['pretrain']['epochs'] == 4
    # the pre-trained loss is below the random initial one
    assert meta['pretrain']['final_loss'] < meta['pretrain']['initial_loss']
    ds, info = load_dataset(data)
    assert len(ds.q) == 300 and info['box'] == 0.3


def test_bad_arguments_are_refused(tmp_path, capsys):
    assert pretrain_cli.main(['--output', str(tmp_path / 'w.npz'), '--samples', '1']) == 2
    assert 'need --samples' in capsys.readouterr().err
    assert not (tmp_path / 'w.npz').exists()


def test_config_with_other_shape_gives_weights_of_that_shape(tmp_path):
    yaml = tmp_path / 'c.yaml'
    yaml.write_text('dlc_controller:\n  ros__parameters:\n    hidden_sizes: [8, 8]\n'
                    '    activation: tanh\n    joint_names: [a]\n')
    out = tmp_path / 'w.npz'
    assert pretrain_cli.main(['--output', str(out), '--samples', '100', '--epochs', '1',
                              '--config', str(yaml)]) == 0
    header, _ = read_weights(out)
    assert header['hidden_sizes'] == (8, 8) and header['activation'] == 'tanh'
    with pytest.raises(WeightsFileError, match='hidden_sizes'):
        DeepJacobianController(ControllerConfig()).load(out)
