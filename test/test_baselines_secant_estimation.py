"""A4 Broyden / RLS Jacobian estimation from measured increments."""

from baselines_support import HOME_Q3, ur5e_jacobian
from core_support import closed_loop, Q0
import numpy as np
import pytest

from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.baselines.secant_estimation import SecantJacobianController
from dlc_ros.core.config import ControllerConfig


def feed(ctrl, q, x):
    return ctrl.step(q, np.zeros(3), x, x, np.zeros(3), 0.002, 0.0)


def test_broyden_satisfies_the_secant_condition_and_keeps_orthogonal_directions():
    rng = np.random.default_rng(0)
    J0 = rng.normal(size=(3, 3))
    ctrl = SecantJacobianController(J0, regularization=0.0)
    q0, x0 = rng.normal(size=3), rng.normal(size=3)
    dq, dx = 1e-3 * rng.normal(size=3), 1e-3 * rng.normal(size=3)
    feed(ctrl, q0, x0)
    res = feed(ctrl, q0 + dq, x0 + dx)
    np.testing.assert_allclose(ctrl.J @ dq, dx, atol=1e-15)
    v = np.cross(dq, rng.normal(size=3))           # v orthogonal to dq
    np.testing.assert_allclose(ctrl.J @ v, J0 @ v, atol=1e-12)
    assert res.learning_applied


def test_rls_identifies_a_constant_jacobian_under_excitation():
    rng = np.random.default_rng(1)
    J_true = rng.normal(size=(3, 3))
    # A weak prior (large P0) so that the data dominate after a few samples.
    ctrl = SecantJacobianController(np.eye(3), method='rls', forgetting=1.0,
                                    initial_covariance=1e9, covariance_limit=1e10)
    q, x = np.zeros(3), np.zeros(3)
    for _ in range(100):
        feed(ctrl, q, x)
        dq = 1e-2 * rng.normal(size=3)
        q, x = q + dq, x + J_true @ dq
    np.testing.assert_allclose(ctrl.J, J_true, atol=1e-6)


def test_no_update_without_motion_or_when_frozen():
    ctrl = SecantJacobianController(np.eye(3))
    feed(ctrl, np.zeros(3), np.zeros(3))
    feed(ctrl, np.zeros(3), np.ones(3))           # dq = 0: no information
    np.testing.assert_array_equal(ctrl.J, np.eye(3))
    ctrl.learning_enabled = False
    feed(ctrl, np.ones(3), np.ones(3))
    np.testing.assert_array_equal(ctrl.J, np.eye(3))


def test_short_increments_accumulate_until_informative():
    # Steps of 1e-4 rad with min_increment 2.5e-4: the first two are kept back, the third
    # completes a chord of 3e-4 rad from the first sample and is used (exactly, J is linear).
    rng = np.random.default_rng(2)
    J_true = rng.normal(size=(3, 3))
    ctrl = SecantJacobianController(np.eye(3), regularization=0.0, min_increment=2.5e-4,
                                    max_jacobian_norm=10.0)
    d = np.array([1e-4, 0.0, 0.0])
    results = [feed(ctrl, k * d, J_true @ (k * d)) for k in range(4)]
    assert [r.learning_applied for r in results] == [False, False, False, True]
    np.testing.assert_allclose(ctrl.J[:, 0], J_true[:, 0], rtol=1e-9)
    np.testing.assert_array_equal(ctrl.J[:, 1:], np.eye(3)[:, 1:])


def test_measurement_noise_sets_the_shortest_useful_displacement():
    # sigma 0.2 mm: an increment is used once |J_hat dq| >= 10 sigma = 2 mm (J_hat = I).
    ctrl = SecantJacobianController(np.eye(3), measurement_noise=2e-4)
    feed(ctrl, np.zeros(3), np.zeros(3))
    assert not feed(ctrl, np.array([1.9e-3, 0, 0]), np.array([3e-3, 0, 0])).learning_applied
    assert feed(ctrl, np.array([2.1e-3, 0, 0]), np.array([3e-3, 0, 0])).learning_applied
    with pytest.raises(ValueError, match='measurement_noise'):
        SecantJacobianController(np.eye(3), measurement_noise=-1.0)


@pytest.mark.parametrize('method', ['broyden', 'rls'])
def test_a_jump_of_the_measured_point_is_not_learned_and_restarts_the_chord(method):
    # A 0.15 m jump over 1e-3 rad (a tool grasped) exceeds max_jacobian_norm |dq|: skipped;
    # the next increment starts after the jump and is used.
    J_true = np.diag([0.5, 0.7, 0.9])
    ctrl = SecantJacobianController(J_true.copy(), method=method)
    d = np.array([1e-3, 2e-3, -1e-3])
    jump = np.array([0.0, 0.0, 0.15])
    feed(ctrl, np.zeros(3), np.zeros(3))
    res = feed(ctrl, d, J_true @ d + jump)
    assert not res.learning_applied
    np.testing.assert_array_equal(ctrl.J, J_true)
    res = feed(ctrl, 2 * d, J_true @ (2 * d) + jump)
    assert res.learning_applied
    np.testing.assert_allclose(ctrl.J, J_true, atol=1e-9)


@pytest.mark.parametrize('method, bound', [('broyden', 0.2e-3), ('rls', 1.0e-3)])
def test_estimation_from_the_home_jacobian_tracks_far_from_home(method, bound):
    J_home = ur5e_jacobian(HOME_Q3)
    assert np.linalg.norm(J_home - ur5e_jacobian(Q0)) > 0.3 * np.linalg.norm(J_home)
    frozen = make_baseline(method, ControllerConfig.tracking(), initial_jacobian=J_home)
    frozen.learning_enabled = False
    bad = closed_loop(frozen, ur5e_jacobian, laps=1, period=4.0)
    ctrl = make_baseline(method, ControllerConfig.tracking(), initial_jacobian=J_home)
    out = closed_loop(ctrl, ur5e_jacobian, laps=3, period=4.0)
    assert out['rms'][-1] < bound
    assert out['rms'][-1] < 0.1 * bad['rms'][0]


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match='method'):
        SecantJacobianController(np.eye(3), method='newton')
    with pytest.raises(ValueError, match='forgetting'):
        SecantJacobianController(np.eye(3), method='rls', forgetting=1.5)
