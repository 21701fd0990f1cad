"""Every baseline honours the controller interface: shapes, NaN guard, labels, limits."""

from baselines_support import HOME_Q3, ur5e_jacobian, WRISTS
import numpy as np
import pytest

from dlc_ros.core.baselines import BASELINES, make_baseline
from dlc_ros.core.config import ControllerConfig
from dlc_ros.robots import ur5e

KWARGS = {
    'known_jacobian': {'jacobian_fn': ur5e_jacobian},
    'broyden': {'initial_jacobian': ur5e_jacobian(HOME_Q3)},
    'rls': {'initial_jacobian': ur5e_jacobian(HOME_Q3)},
    'adaptive_jacobian': {'dh_table': ur5e.TABLE, 'fixed_angles': WRISTS},
}


def build(name, **cfg):
    ctrl = make_baseline(name, ControllerConfig.tracking(**cfg), **KWARGS.get(name, {}))
    if name == 'single_layer':
        ctrl.W[:] = np.random.default_rng(0).normal(size=ctrl.W.shape)
    return ctrl


def step(ctrl, x_d=(0.01, 0.0, 0.0), q=HOME_Q3, qdot=np.zeros(3)):
    return ctrl.step(q, qdot, np.zeros(3), np.asarray(x_d), np.zeros(3), 0.002, 0.0)


@pytest.mark.parametrize('name', BASELINES)
def test_step_result_shapes_and_labels(name):
    ctrl = build(name)
    ctrl.reset(np.zeros(3))
    res = step(ctrl)
    assert res.ok and res.status in ('OK', 'WARN')
    assert res.qdot.shape == (3,) and np.all(np.isfinite(res.qdot))
    assert res.jacobian.shape == (3, 3)
    np.testing.assert_allclose(res.tracking_error, [-0.01, 0.0, 0.0])
    assert len(ctrl.learning_state_labels()) == len(res.learning_state())
    assert ctrl.jacobian(HOME_Q3).shape == (3, 3)


@pytest.mark.parametrize('name', BASELINES)
@pytest.mark.parametrize('field', ['q', 'qdot', 'x_d'])
def test_nan_input_gives_zero_velocity_and_error(name, field):
    ctrl = build(name)
    bad = np.array([0.1, np.nan, 0.0])
    res = step(ctrl, **{field: bad})
    assert not res.ok and res.status == 'ERROR'
    np.testing.assert_array_equal(res.qdot, np.zeros(3))
    assert step(ctrl).ok                       # bad input does not latch


@pytest.mark.parametrize('name', BASELINES)
def test_velocity_limit_scales_the_whole_vector(name):
    ctrl = build(name, max_joint_velocity=1e-3)
    res = step(ctrl, x_d=(0.05, -0.03, 0.02))
    assert np.max(np.abs(res.qdot)) <= 1e-3 + 1e-15
    assert res.velocity_scaled


def test_unknown_name_lists_the_choices():
    with pytest.raises(ValueError, match='known_jacobian'):
        make_baseline('pid')
