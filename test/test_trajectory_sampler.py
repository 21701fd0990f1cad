"""Piecewise Hermite sampler and trajectory validation (no ROS)."""

import numpy as np
import pytest

from dlc_ros.trajectory import compose
from dlc_ros.trajectory.sampler import estimate_velocities, PiecewiseTrajectory
from dlc_ros.trajectory.validation import validate_trajectory


def _samples(traj, t):
    out = [traj.sample(float(s)) for s in t]
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


def test_sampler_reproduces_points_and_analytic_shape():
    plan = compose.lemniscate_plan(period=20.0, laps=1, rate=100.0)
    traj = PiecewiseTrajectory(plan.times, plan.positions, plan.velocities)
    for i in (0, 137, 1000, 1999):
        x, v = traj.sample(plan.times[i])
        np.testing.assert_allclose(x, plan.positions[i], atol=1e-15)
        np.testing.assert_allclose(v, plan.velocities[i], atol=1e-12)
    # between samples the Hermite interpolant stays within micrometres of the shape
    t = np.random.default_rng(1).uniform(0, 20, 300)
    fine = compose.lemniscate_plan(period=20.0, laps=1, rate=100000.0)
    xs, _ = _samples(traj, t)
    idx = np.round(t * 100000).astype(int)
    np.testing.assert_allclose(xs, fine.positions[idx], atol=2e-6)


def test_sampler_continuity_and_derivative():
    rng = np.random.default_rng(2)
    times = np.cumsum(rng.uniform(0.1, 1.0, 8))
    pos = rng.normal(size=(8, 3)) * 0.1
    for vel in (None, rng.normal(size=(8, 3)) * 0.05):
        traj = PiecewiseTrajectory(times, pos, vel)
        eps = 1e-9
        for tk in times[1:-1]:
            a, va = traj.sample(tk - eps)
            b, vb = traj.sample(tk + eps)
            np.testing.assert_allclose(a, b, atol=1e-8)
            np.testing.assert_allclose(va, vb, atol=1e-6)
        t = rng.uniform(times[0] + 1e-3, times[-1] - 1e-3, 100)
        h = 1e-6
        for s in t:
            fd = (traj.sample(s + h)[0] - traj.sample(s - h)[0]) / (2 * h)
            np.testing.assert_allclose(traj.sample(s)[1], fd, atol=1e-6)


def test_sampler_hold_setpoint_and_prefix():
    p = np.array([[0.1, 0.2, 0.3]])
    setpoint = PiecewiseTrajectory([0.0], p)
    for t in (-1.0, 0.0, 5.0):
        x, v = setpoint.sample(t)
        np.testing.assert_allclose(x, p[0])
        np.testing.assert_allclose(v, 0.0)
    start = np.array([0.0, 0.0, 0.0])
    moving = PiecewiseTrajectory([2.0], p, start_position=start)
    np.testing.assert_allclose(moving.sample(0.0)[0], start)
    np.testing.assert_allclose(moving.sample(1.0)[0], 0.5 * p[0], atol=1e-15)
    np.testing.assert_allclose(moving.sample(2.0)[0], p[0])
    np.testing.assert_allclose(moving.sample(9.0), [p[0], np.zeros(3)])
    np.testing.assert_allclose(moving.sample(0.0)[1], 0.0)
    assert moving.duration == 2.0


def test_estimated_velocities_exact_for_quadratics():
    t = np.array([0.0, 0.3, 1.0, 1.2, 2.0])
    pos = np.stack([t ** 2, 3 * t, -t ** 2 + t], axis=1)
    v = estimate_velocities(t, pos)
    expect = np.stack([2 * t, 3 + 0 * t, -2 * t + 1], axis=1)
    np.testing.assert_allclose(v[1:-1], expect[1:-1], atol=1e-12)
    np.testing.assert_allclose(v[[0, -1]], 0.0)


def _good():
    return dict(joint_names=['tool0'], frame_id='base', times=np.array([0.0, 0.5, 1.0]),
                positions=np.zeros((3, 3)), velocities=np.zeros((3, 3)),
                transform_counts=[1, 1, 1], velocity_counts=[1, 1, 1])


def test_validation_accepts_good_messages():
    assert validate_trajectory(**_good()) == (True, '')
    g = _good()
    g.update(velocities=None, velocity_counts=[0, 0, 0])
    assert validate_trajectory(**g) == (True, '')


def _mutate(key, value):
    def mutation(m):
        m[key] = value
    return mutation


def _set_item(key, index, value):
    def mutation(m):
        arr = np.array(m[key], dtype=float)
        arr[index] = value
        m[key] = arr
    return mutation


MUTATIONS = {
    'wrong joint': _mutate('joint_names', ['tool1']),
    'two joints': _mutate('joint_names', ['tool0', 'tool0']),
    'no joints': _mutate('joint_names', []),
    'wrong frame': _mutate('frame_id', 'world'),
    'empty frame': _mutate('frame_id', ''),
    'empty': lambda m: m.update(times=np.zeros(0), positions=np.zeros((0, 3)),
                                velocities=None, transform_counts=[], velocity_counts=[]),
    'missing transform': _mutate('transform_counts', [1, 0, 1]),
    'mixed velocities': _mutate('velocity_counts', [1, 0, 1]),
    'nan time': _set_item('times', 1, np.nan),
    'negative time': _set_item('times', 0, -0.1),
    'equal times': _set_item('times', 2, 0.5),
    'decreasing times': _set_item('times', 1, 2.0),
    'nan position': _set_item('positions', (1, 2), np.nan),
    'inf position': _set_item('positions', (0, 0), np.inf),
    'nan velocity': _set_item('velocities', (2, 1), np.nan),
    'wrong position shape': _mutate('positions', np.zeros((2, 3))),
}


@pytest.mark.parametrize('name', sorted(MUTATIONS))
def test_validation_rejects_each_mutation(name):
    msg = _good()
    MUTATIONS[name](msg)
    ok, reason = validate_trajectory(**msg)
    assert not ok
    assert reason
    # the function has no side effects on the good template
    assert validate_trajectory(**_good())[0]
