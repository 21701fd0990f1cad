"""The A2 regressor is exact: Y(q, qdot) theta_true = J_true(q) qdot (Cheah et al. 2006)."""

import numpy as np
import pytest

from dlc_ros import robots
from dlc_ros.core.baselines.dh_regressor import DHRegressor, length_parameters
from dlc_ros.robots import ur5e as kin


def regressor(robot, num_joints, fixed_angles):
    table = robot.dh
    return DHRegressor(table.d, table.a, table.alpha, num_joints, fixed_angles)


@pytest.mark.parametrize('name', robots.ROBOTS)
@pytest.mark.parametrize('num_joints', [3, None])
def test_regressor_times_true_lengths_is_true_jacobian_times_qdot(name, num_joints):
    robot = robots.get(name)
    m = num_joints or robot.num_joints
    rng = np.random.default_rng(7)
    reg = regressor(robot, m, rng.uniform(-3, 3, robot.num_joints - m))
    theta = reg.true_theta
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, m)
        qdot = rng.normal(size=m)
        full_q = np.concatenate([q, reg.fixed_angles])
        jac = robot.position_jacobian(full_q)[:, :m]
        np.testing.assert_allclose(reg.regressor(q, qdot) @ theta, jac @ qdot, rtol=0, atol=1e-12)
        np.testing.assert_allclose(reg.jacobian(q, theta), jac, rtol=0, atol=1e-12)


def test_regressor_matches_finite_difference_of_fk_with_other_lengths():
    # Linearity in theta: with made-up lengths the regressor still equals the
    # velocity of the DH forward kinematics built from those lengths.
    rng = np.random.default_rng(3)
    reg = regressor(robots.get('ur5e'), 3, kin.HOME_Q[3:])
    theta = reg.true_theta * rng.uniform(0.5, 1.5, reg.num_parameters)
    d, a = kin.D.copy(), kin.A.copy()
    a[1], a[2], d[3], d[4], d[5] = theta
    q = rng.uniform(-np.pi, np.pi, 3)
    qdot = rng.normal(size=3)
    h = 1e-6

    def fk(angles):
        return kin.tool0_position(np.concatenate([angles, reg.fixed_angles]), d, a)

    fd = (fk(q + h * qdot) - fk(q - h * qdot)) / (2 * h)
    np.testing.assert_allclose(reg.regressor(q, qdot) @ theta, fd, atol=1e-8)


def test_ur5e_parameters_are_the_published_lengths():
    names, _, _, theta = length_parameters(kin.D, kin.A)
    assert names == ('a2', 'a3', 'd4', 'd5', 'd6')
    np.testing.assert_array_equal(theta, [-0.425, -0.3922, 0.1333, 0.0997, 0.0996])


def test_bad_joint_count_is_refused():
    with pytest.raises(ValueError, match='num_joints'):
        regressor(robots.get('ur5e'), 0, kin.HOME_Q)
