"""
The closed-form damped pseudo-inverse (safety.damped_pinv_p3) against numpy's SVD.

The step takes the closed form for a 3 x m J (m >= 3) and the SVD for any
other shape or where the closed form hands over; both must give the
reference maths (safety module doc) to round-off.
"""

import numpy as np
import pytest

from dlc_ros import robots
from dlc_ros.core.baselines.known_jacobian import KnownJacobianController
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.safety import damped_pinv, damped_pinv_p3, damped_pinv_svd


def _reference(J, threshold, lam):
    """Return the damped pinv, singular values and flag from np.linalg.svd (module doc)."""
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    damped = s[-1] < threshold
    lam2 = lam * lam * (1.0 - (s[-1] / threshold) ** 2) if damped else 0.0
    return Vt.T @ np.diag(s / (s * s + lam2)) @ U.T, s, damped


def _matrix(rng, m, s):
    U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(m, m)))
    return U @ np.hstack([np.diag(s), np.zeros((3, m - 3))]) @ V.T


def _spectra(rng, count):
    """Yield singular values: uniform, log-spread (sigma_min down to 1e-6 sigma_max), near ties."""
    for i in range(count):
        if i % 3 == 0:
            s = rng.uniform(0.01, 2.0, 3)
        elif i % 3 == 1:
            s = 10.0 ** rng.uniform(-6.0, 0.3, 3)
        else:
            s = rng.uniform(0.01, 2.0, 3)
            s[1] = s[0] * (1.0 + 10.0 ** rng.uniform(-12.0, -2.0))
        yield np.sort(s)[::-1]


@pytest.mark.parametrize('m', [3, 4, 7])
@pytest.mark.parametrize('threshold', [0.02, 5.0, 1e-5])
def test_closed_form_equals_the_svd_or_hands_over(m, threshold):
    rng = np.random.default_rng(m + int(1e6 * threshold))
    taken = 0
    for i, s_true in enumerate(_spectra(rng, 300)):
        J = _matrix(rng, m, s_true)
        P0, s0, d0 = _reference(J, threshold, 0.02)
        fast = damped_pinv_p3(J.tolist(), threshold, 0.02)
        P, s, damped = damped_pinv(J, threshold, 0.02)
        cond = s0[0] / s0[-1]
        # the SVD itself is only good to eps * cond relative on sigma_min
        np.testing.assert_allclose(s, s0, rtol=1e-10 + 1e-13 * cond)
        np.testing.assert_allclose(P, P0, rtol=0, atol=(1e-10 + 1e-13 * cond) * abs(P0).max())
        if abs(s0[-1] - threshold) > 1e-9 * threshold:
            assert damped == d0
        if fast is not None:
            taken += i % 3 == 0
            np.testing.assert_allclose(fast[0], P, rtol=0, atol=1e-15 * abs(P0).max())
    assert taken >= 90              # of 100 ordinary spectra: the closed form is the rule


@pytest.mark.parametrize('m', [3, 7])
def test_near_singular_and_rank_deficient(m):
    rng = np.random.default_rng(7)
    for s_min in (1e-3, 1e-6, 1e-9, 1e-12, 0.0):
        J = _matrix(rng, m, np.array([0.9, 0.5, s_min]))
        P0, s0, d0 = _reference(J, 0.02, 0.02)
        P, s, damped = damped_pinv(J, 0.02, 0.02)
        assert damped and d0
        np.testing.assert_allclose(P, P0, rtol=0, atol=1e-9 * abs(P0).max())
        assert abs(s[-1] - s0[-1]) <= 1e-13
    J = _matrix(rng, m, np.array([0.9, 0.5, 0.2]))
    J[2] = J[1]                                     # two equal rows: rank 2
    P, s, damped = damped_pinv(J, 0.02, 0.02)
    np.testing.assert_allclose(P, _reference(J, 0.02, 0.02)[0], rtol=1e-9, atol=1e-12)
    assert damped


@pytest.mark.parametrize('shape', [(2, 3), (6, 7), (3, 2), (1, 3), (4, 4)])
def test_other_shapes_take_the_general_path(shape):
    J = np.random.default_rng(3).normal(size=shape)
    P, s, damped = damped_pinv(J, 0.02, 0.02)
    P_svd, s_svd, d_svd = damped_pinv_svd(J.copy(), 0.02, 0.02)
    assert np.array_equal(P, P_svd) and np.array_equal(s, s_svd) and damped == d_svd
    assert s.shape == (min(shape),)
    np.testing.assert_allclose(P, _reference(J, 0.02, 0.02)[0], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize('robot', ['ur5e', 'panda'])
def test_robot_jacobians_take_the_closed_form(robot):
    arm = robots.get(robot)
    J = arm.position_jacobian(np.asarray(arm.home, dtype=float))[:, arm.controlled_indices()]
    fast = damped_pinv_p3(J.tolist(), 0.02, 0.02)
    assert fast is not None
    np.testing.assert_allclose(fast[0], _reference(J, 0.02, 0.02)[0], rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize('task_dim, m', [(3, 3), (3, 7), (2, 3)])
def test_step_command_is_the_reference_resolved_rate(task_dim, m):
    """A0 through the whole pipeline: qdot = J^+ (xdot_d - k_p dx) with the SVD pinv."""
    rng = np.random.default_rng(11)
    cfg = ControllerConfig.tracking(max_joint_velocity=100.0)
    for s_min in (0.3, 0.01, 1e-7):
        J = rng.normal(size=(task_dim, m))
        U, s, Vt = np.linalg.svd(J, full_matrices=False)
        s[-1] = s_min
        J = U @ np.diag(s) @ Vt
        ctrl = KnownJacobianController(cfg, m, task_dim, jacobian_fn=lambda q, J=J: J)
        x, x_d, xdot_d = (rng.normal(scale=0.01, size=task_dim) for _ in range(3))
        res = ctrl.step(np.zeros(m), np.zeros(m), x, x_d, xdot_d, 0.002, 1.0)
        P0, s0, d0 = _reference(J, cfg.damping_sigma_threshold, cfg.damping_max)
        assert res.ok and res.damped == d0
        np.testing.assert_allclose(res.qdot, P0 @ (xdot_d - cfg.kp_final * (x - x_d)),
                                   rtol=1e-9, atol=1e-12)
        assert res.cond == pytest.approx(s0[0] / s0[-1], rel=1e-6)


def test_limit_error_fast_check_is_the_numpy_formula():
    """update_laws.limit_error decides 'nothing to limit' in floats: same result, same bits."""
    from dlc_ros.core.update_laws import limit_error
    rng = np.random.default_rng(5)
    for shape in [(3,), (2, 3), (1, 3), (4, 7)]:
        for scale in (1e-4, 1e-2, 1.0):
            e = rng.normal(scale=scale, size=shape)
            if rng.random() < 0.3:
                e.flat[0] = np.nan
            norms = np.sqrt(np.sum(e * e, axis=-1, keepdims=True))
            reference = e if not np.any(norms > 0.01) else \
                e * np.minimum(1.0, 0.01 / np.maximum(norms, 0.01))
            out = limit_error(e, 0.01)
            assert np.array_equal(out, reference, equal_nan=True)
            assert (out is e) == (reference is e)
