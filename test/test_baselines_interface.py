"""Every registered controller honours the pipeline: shapes, NaN guard, labels, limits, latches."""

from baselines_support import HOME_Q3, ur5e_jacobian, WRISTS
import numpy as np
import pytest

from dlc_ros.core import registry
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.pipeline import LEARNING
from dlc_ros.robots import ur5e

NAMES = registry.names()

#: What a host supplies for each need (as the node and the benchmark do).
SUPPLIES = {
    registry.TRUE_JACOBIAN: {'jacobian_fn': ur5e_jacobian},
    registry.INITIAL_JACOBIAN: {'initial_jacobian': ur5e_jacobian(HOME_Q3)},
    registry.KINEMATIC_STRUCTURE: {'dh_table': ur5e.TABLE, 'fixed_angles': WRISTS},
    registry.POSE_NOISE: {'measurement_noise': 0.0},
}


def build(name, **cfg):
    kwargs = {}
    for need in registry.info(name).needs:
        kwargs.update(SUPPLIES[need])
    ctrl = registry.make(name, ControllerConfig.tracking(**cfg), **kwargs)
    if name == 'single_layer':
        ctrl.W[:] = np.random.default_rng(0).normal(size=ctrl.W.shape)
    return ctrl


def step(ctrl, x_d=(0.01, 0.0, 0.0), q=HOME_Q3, qdot=np.zeros(3), x=np.zeros(3)):
    return ctrl.step(q, qdot, x, np.asarray(x_d), np.zeros(3), 0.002, 0.0)


def test_every_baseline_module_is_registered():
    assert {'deep', 'known_jacobian', 'frozen_network', 'adaptive_jacobian', 'single_layer',
            'broyden', 'rls', 'tracking_only'} <= set(NAMES)


@pytest.mark.parametrize('name', NAMES)
def test_step_result_shapes_and_labels(name):
    ctrl = build(name)
    ctrl.reset(np.zeros(3))
    res = step(ctrl)
    assert res.ok and res.status in ('OK', 'WARN')
    assert res.qdot.shape == (3,) and np.all(np.isfinite(res.qdot))
    assert res.jacobian.shape == (3, 3)
    assert res.estimated_errors.shape == (ctrl.num_modules, 3)
    np.testing.assert_allclose(res.tracking_error, [-0.01, 0.0, 0.0])
    assert len(ctrl.learning_state_labels()) == len(res.learning_state())
    assert ctrl.jacobian(HOME_Q3).shape == (3, 3)


@pytest.mark.parametrize('name', NAMES)
@pytest.mark.parametrize('field', ['q', 'qdot', 'x_d'])
def test_nan_input_gives_zero_velocity_and_error(name, field):
    ctrl = build(name)
    bad = np.array([0.1, np.nan, 0.0])
    res = step(ctrl, **{field: bad})
    assert not res.ok and res.status == 'ERROR'
    np.testing.assert_array_equal(res.qdot, np.zeros(3))
    assert len(res.learning_state()) == len(ctrl.learning_state_labels())
    assert step(ctrl).ok                       # bad input does not latch


@pytest.mark.parametrize('name', NAMES)
def test_velocity_limit_scales_the_whole_vector(name):
    ctrl = build(name, max_joint_velocity=1e-3)
    res = step(ctrl, x_d=(0.05, -0.03, 0.02))
    assert np.max(np.abs(res.qdot)) <= 1e-3 + 1e-15
    assert res.velocity_scaled


@pytest.mark.parametrize('name', NAMES)
def test_command_norm_guard_latches_for_every_controller(name):
    ctrl = build(name, command_norm_limit=1e-6)
    res = step(ctrl)
    assert res.status == 'ERROR' and 'command_norm_limit' in res.reason
    np.testing.assert_array_equal(res.qdot, np.zeros(3))
    ctrl.set_config(ctrl.config.replace(command_norm_limit=1e3))
    assert 'latched' in step(ctrl).reason
    ctrl.clear_fault()
    assert step(ctrl).ok


LEARNERS = [n for n in NAMES if LEARNING in build(n).capabilities]


@pytest.mark.parametrize('name', LEARNERS)
def test_an_over_limit_update_latches_an_error_for_every_learner(name):
    """The same divergence guard everywhere: nothing committed, ERROR latched."""
    ctrl = build(name)
    ctrl.reset(np.zeros(3))
    # a moving arm with a tracking error, so every learner has something to learn
    step(ctrl, q=HOME_Q3, x=np.zeros(3))
    q1, x1 = HOME_Q3 + 0.01, np.array([0.002, -0.001, 0.001])
    norms = [float(np.linalg.norm(a)) for a in ctrl.parameters()]
    before = [a.copy() for a in ctrl.parameters()]
    # a limit just above today's norms: the first update that grows one trips it
    ctrl.set_config(ctrl.config.replace(weight_norm_limit=max(norms) * (1 + 1e-12)))
    ctrl.select_kernel('numpy')       # the patched hook below is the numpy step's
    original = type(ctrl).learn

    def growing(self, s):
        new = original(self, s)
        return None if new is None else [10.0 * a for a in new]
    type(ctrl).learn = growing
    try:
        res = ctrl.step(q1, np.full(3, 0.5), x1, np.zeros(3), np.zeros(3), 0.002, 0.0)
    finally:
        type(ctrl).learn = original
    assert res.status == 'ERROR' and 'weight_norm_limit' in res.reason, res.reason
    assert 'rejected' in res.reason
    np.testing.assert_array_equal(res.qdot, np.zeros(3))
    assert all(np.array_equal(a, b) for a, b in zip(before, ctrl.parameters()))
    assert 'latched' in step(ctrl).reason


def test_unknown_name_lists_the_choices():
    with pytest.raises(ValueError, match='known_jacobian'):
        registry.make('pid')
