"""Trajectory maths: lemniscate, circle, moves, composite plans (no ROS)."""

import numpy as np
import pytest

from dlc_ros.trajectory import compose, shapes
from dlc_ros.trajectory.profiles import quintic, smooth_cubic


def _fd(fn, t, h=1e-6):
    """Central finite difference of the positions returned by fn(t)."""
    return (fn(t + h)[0] - fn(t - h)[0]) / (2 * h)


def test_profiles_boundary_conditions():
    for prof in (smooth_cubic, quintic):
        s, ds = prof(np.array([0.0, 1.0]))
        np.testing.assert_allclose(s, [0.0, 1.0], atol=1e-15)
        np.testing.assert_allclose(ds, [0.0, 0.0], atol=1e-15)
        u = np.linspace(0.01, 0.99, 50)
        h = 1e-7
        np.testing.assert_allclose(prof(u)[1], (prof(u + h)[0] - prof(u - h)[0]) / (2 * h),
                                   rtol=1e-6, atol=1e-8)


def test_lemniscate_theta_boundaries():
    period = 20.0
    theta, dtheta = shapes.lemniscate_theta(np.array([0.0, period]), period)
    np.testing.assert_allclose(theta, [0.0, 2 * np.pi], atol=1e-12)
    np.testing.assert_allclose(dtheta, [0.0, 0.0], atol=1e-12)
    theta3, _ = shapes.lemniscate_theta(np.array([period, 2 * period, 3 * period]), period, 3)
    np.testing.assert_allclose(theta3, [2 * np.pi, 4 * np.pi, 6 * np.pi], atol=1e-12)
    # theta is monotonic over several laps
    t = np.linspace(0, 3 * period, 3001)
    assert np.all(np.diff(shapes.lemniscate_theta(t, period, 3)[0]) >= 0.0)


def test_lemniscate_start_and_formula():
    x, v = shapes.lemniscate(np.array([0.0, 20.0]))
    np.testing.assert_allclose(x[0], [-0.4, -0.29, -0.05], atol=1e-15)
    np.testing.assert_allclose(x[1], x[0], atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    # independent evaluation of the paper's formula at a random angle
    th = 1.234
    expect = shapes.PAPER_CENTRE + np.cos(th) / (1 + np.sin(th) ** 2) * (
        shapes.PAPER_R1 + np.sin(th) * shapes.PAPER_R2)
    np.testing.assert_allclose(shapes.lemniscate_point([th])[0][0], expect, atol=1e-15)


@pytest.mark.parametrize('laps', [1, 2])
def test_lemniscate_velocity_is_derivative(laps):
    rng = np.random.default_rng(0)
    t = rng.uniform(0.01, 20.0 * laps - 0.01, 200)

    def fn(tt):
        return shapes.lemniscate(tt, 20.0, laps)

    np.testing.assert_allclose(fn(t)[1], _fd(fn, t), atol=1e-7)
    th = rng.uniform(0, 2 * np.pi, 100)
    h = 1e-6
    fd = (shapes.lemniscate_point(th + h)[0] - shapes.lemniscate_point(th - h)[0]) / (2 * h)
    np.testing.assert_allclose(shapes.lemniscate_point(th)[1], fd, atol=1e-8)


def test_circle_geometry_and_velocity():
    centre, radius, normal = np.array([0.1, -0.4, 0.3]), 0.05, np.array([1.0, 1.0, 1.0])
    t = np.linspace(0.0, 16.0, 801)

    def fn(tt):
        return shapes.circle(tt, centre, radius, normal, 8.0, 2)

    p, v = fn(t)
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), radius, atol=1e-14)
    np.testing.assert_allclose((p - centre) @ normal, 0.0, atol=1e-14)
    np.testing.assert_allclose(v[[0, 400, 800]], 0.0, atol=1e-15)
    inner = np.r_[1:400, 401:800]  # finite differences straddle the lap boundary kink
    np.testing.assert_allclose(v[inner], _fd(fn, t[inner]), atol=1e-8)


def test_move_endpoints_and_velocity():
    a, b = np.array([0.1, 0.2, 0.3]), np.array([0.2, 0.1, 0.35])
    p, v = shapes.move(np.array([0.0, 2.0, 3.0]), a, b, 2.0)
    np.testing.assert_allclose(p, [a, b, b], atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    t = np.linspace(0.05, 1.95, 40)

    def fn(tt):
        return shapes.move(tt, a, b, 2.0)

    np.testing.assert_allclose(fn(t)[1], _fd(fn, t), atol=1e-8)


def test_lemniscate_plan_with_approach():
    home, init = shapes.PAPER_HOME_POSITION, shapes.PAPER_INITIAL_POSITION
    plan = compose.lemniscate_plan(period=20.0, laps=2, rate=100.0, initial_position=init,
                                   approach_duration=6.0, start_position=home,
                                   start_duration=4.0)
    assert plan.shape_start == pytest.approx(10.0)
    assert plan.duration == pytest.approx(50.0)
    np.testing.assert_allclose(plan.positions[0], home)
    i4 = int(np.argmin(abs(plan.times - 4.0)))
    np.testing.assert_allclose(plan.positions[i4], init, atol=1e-12)
    i10 = int(np.argmin(abs(plan.times - 10.0)))
    np.testing.assert_allclose(plan.positions[i10], shapes.lemniscate_start(), atol=1e-12)
    assert np.all(np.diff(plan.times) > 0)
    np.testing.assert_allclose(np.diff(plan.times), 0.01, atol=1e-9)
    # no jump anywhere: consecutive points at 100 Hz are within v_max * dt
    step = np.linalg.norm(np.diff(plan.positions, axis=0), axis=1)
    vmax = np.linalg.norm(plan.velocities, axis=1).max()
    assert step.max() <= vmax * 0.01 * 1.01
    np.testing.assert_allclose(plan.velocities[[0, i4, i10, -1]], 0.0, atol=1e-12)


def test_lemniscate_plan_without_approach():
    plan = compose.lemniscate_plan(period=10.0, laps=1, rate=50.0)
    assert plan.shape_start == 0.0
    assert len(plan.times) == 501
    np.testing.assert_allclose(plan.positions[0], shapes.lemniscate_start())


def test_circle_plan_and_bad_rate():
    plan = compose.circle_plan([0, 0, 0.5], 0.1, period=4.0, laps=1, rate=10.0,
                               start_position=[0.0, 0.0, 0.5], approach_duration=2.0)
    assert plan.shape_start == pytest.approx(2.0)
    np.testing.assert_allclose(plan.positions[20], [0.1, 0.0, 0.5], atol=1e-12)
    with pytest.raises(ValueError):
        compose.move_plan([0, 0, 0], [1, 0, 0], 1.0, rate=0.0)
    with pytest.raises(ValueError):
        compose.move_plan([0, 0, 0], [1, 0, 0], 0.0)
