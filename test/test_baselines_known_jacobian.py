"""A0 known-Jacobian resolved-rate control: the ceiling of the benchmark."""

from baselines_support import ur5e_jacobian
from core_support import closed_loop
import numpy as np

from dlc_ros.core.baselines import make_baseline
from dlc_ros.core.config import ControllerConfig


def test_tracks_the_lemniscate_with_the_true_jacobian():
    ctrl = make_baseline('known_jacobian', ControllerConfig.tracking(),
                         jacobian_fn=ur5e_jacobian)
    out = closed_loop(ctrl, ur5e_jacobian, laps=2, period=4.0)
    # k_p = 10 at 2 ms: only the one-step lag of explicit Euler is left.
    assert out['max'][-1] < 1e-4
    assert out['statuses'] == {'OK'}


def test_a_wrong_jacobian_is_much_worse():
    # The same law with a 40 % gain error and a swapped column: the metric of
    # the test above separates a correct from a broken Jacobian.
    def wrong(q):
        return 0.6 * ur5e_jacobian(q)[:, [1, 0, 2]]

    out = closed_loop(make_baseline('known_jacobian', ControllerConfig.tracking(),
                                    jacobian_fn=wrong), ur5e_jacobian, laps=1, period=4.0)
    assert out['max'][-1] > 1e-3


def test_callable_gets_q_and_nan_jacobian_gives_zero_velocity():
    seen = []

    def jac(q):
        seen.append(q.copy())
        return np.full((3, 3), np.nan)

    ctrl = make_baseline('known_jacobian', None, jacobian_fn=jac)
    res = ctrl.step([0.1, 0.2, 0.3], np.zeros(3), np.zeros(3), np.ones(3) * 0.01,
                    np.zeros(3), 0.002, 0.0)
    np.testing.assert_array_equal(seen[0], [0.1, 0.2, 0.3])
    assert not res.ok and res.status == 'ERROR' and 'Jacobian' in res.reason
    np.testing.assert_array_equal(res.qdot, np.zeros(3))
    # Bad input, not a fault: a good Jacobian afterwards works again.
    ctrl.jacobian_fn = ur5e_jacobian
    assert ctrl.step([0.1, 0.2, 0.3], np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3),
                     0.002, 0.0).ok
