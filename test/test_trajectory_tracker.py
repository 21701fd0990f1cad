"""Active/pending trajectory bookkeeping of the controller (no ROS)."""

import numpy as np

from dlc_ros.trajectory.tracker import DesiredTracker, HOLDING, TRACKING, WAITING


def test_idle_then_start_now_from_measured_position():
    tr = DesiredTracker()
    x = np.array([0.1, 0.2, 0.3])
    assert tr.sample(5.0, x) is None and not tr.active
    tr.submit(np.array([1.0]), np.array([[0.2, 0.2, 0.3]]))
    xd, vd, t_traj, phase = tr.sample(5.0, x)
    np.testing.assert_allclose(xd, x)
    assert t_traj == 0.0 and phase == TRACKING
    xd, _, t_traj, _ = tr.sample(5.5, x)
    np.testing.assert_allclose(xd, [0.15, 0.2, 0.3], atol=1e-15)
    xd, vd, t_traj, phase = tr.sample(7.0, x)
    assert phase == HOLDING and t_traj == 2.0
    np.testing.assert_allclose(vd, 0.0)


def test_stamped_start_and_replacement_continuity():
    tr = DesiredTracker()
    x = np.zeros(3)
    tr.submit(np.array([0.0, 1.0]), np.array([[0, 0, 0], [1.0, 0, 0]]), stamp=10.0)
    assert tr.sample(9.0, x)[3] == WAITING
    a = tr.sample(10.5, x)
    tr.submit(np.array([0.5]), np.array([[0, 1.0, 0]]))
    b = tr.sample(10.5, x)
    np.testing.assert_allclose(b[0], a[0])  # new one starts where the desired was
    np.testing.assert_allclose(b[1], a[1])  # with the same velocity
    assert b[2] == 0.0 and tr.generation == 2
