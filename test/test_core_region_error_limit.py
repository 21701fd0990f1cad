"""region_error_limit (eqR1): the region error is clipped per axis (control law, learning)."""

from core_support import sigma_floor_step
import numpy as np
import pytest

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController


def _command(limit, dx, learning=False):
    cfg = ControllerConfig(region_error_limit=limit, command_norm_limit=1e9,
                           max_joint_velocity=100.0, kp_initial=10.0, kp_final=10.0,
                           learning_enabled=learning)
    ctrl = DeepJacobianController(cfg)
    q = np.array([0.3, -1.2, 1.1])
    x = np.array([0.1, -0.4, 0.3])
    ctrl.reset(x)
    res = ctrl.step(q, np.zeros(3), x, x - dx, np.zeros(3), 0.002, 1.0)
    assert res.ok, res.reason
    return ctrl, res.qdot


def test_small_region_errors_are_the_papers():
    dx = np.array([2e-3, -1.5e-3, 0.5e-3])        # |Delta xi_i| < 0.1 m: nothing clipped
    np.testing.assert_allclose(_command(0.1, dx)[1], _command(0.0, dx)[1], rtol=1e-12)


def test_large_region_errors_give_a_bounded_command():
    dx = np.array([0.05, -0.03, 0.02])            # cubic: Delta xi_1 = 124 m
    ctrl, free = _command(0.0, dx)
    _, limited = _command(0.1, dx)
    J = ctrl.jacobian(np.array([0.3, -1.2, 1.1]))
    E = np.clip(((dx / 1e-3) ** 2 - 1.0) * dx, -0.1, 0.1)
    ks_part = np.linalg.pinv(J) @ (-1e-3 * np.sign(dx))
    np.testing.assert_allclose(limited, ks_part - 10.0 * J.T @ E, rtol=1e-6, atol=1e-9)
    assert np.linalg.norm(free) > 50.0 > np.linalg.norm(limited)


@pytest.mark.parametrize('joints', [3, 7])
def test_sigma_floor_step_raises_the_smallest_singular_value(joints):
    """
    eqP1: with no error to learn from, only the barrier moves the weights, upwards in sigma.

    The push follows sigma_min's own singular vectors, so sigma_min moves at first
    order and the other singular values hardly do.  7 joints (a redundant arm): a
    null-space direction of J_hat instead of sigma_min's right vector moves sigma_min
    only at second order (1e-5 against 3e-4 for another singular value, measured).
    """
    change = sigma_floor_step(DeepJacobianController, joints)
    assert np.all(change[0.0][0] == 0.0)          # zero error, zero qdot: nothing learned
    assert not any(change[0.0][1])
    moved = change[10.0][0]
    assert moved[-1] > 0.0
    assert moved[-1] > 10.0 * np.max(np.abs(moved[:-1])), moved
