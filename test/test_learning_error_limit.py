"""learning_error_limit: the update laws see at most this error (update_laws.limit_error)."""

import numpy as np
import pytest

from dlc_ros.core.baselines.single_layer import SingleLayerController
from dlc_ros.core.baselines.tracking_only import TrackingOnlyDeepController
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.update_laws import limit_error


def test_limit_error_scales_long_rows_only_and_keeps_directions():
    e = np.array([[0.0, 0.15, 0.0], [3e-3, -4e-3, 0.0]])
    out = limit_error(e, 0.01)
    np.testing.assert_allclose(out[0], [0.0, 0.01, 0.0])
    np.testing.assert_array_equal(out[1], e[1])
    assert limit_error(e, 0.0) is e
    np.testing.assert_allclose(limit_error(np.array([0.0, 0.0, -0.2]), 0.05), [0, 0, -0.05])


@pytest.mark.parametrize('cls', [DeepJacobianController, TrackingOnlyDeepController,
                                 SingleLayerController])
def test_a_large_error_learns_like_the_limited_error_and_commands_with_the_whole_one(cls):
    # The observers see x, not x_d, so only the tracking error differs between the runs.
    q, qdot, x = np.array([0.1, -1.2, 1.1]), np.array([0.3, -0.2, 0.4]), np.array([0.1, 0.2, 0.3])
    u = np.array([0.6, 0.0, 0.8])
    runs = {}
    for limit, err in ((0.01, 0.15), (0.0, 0.01), (0.0, 0.15)):
        ctrl = cls(ControllerConfig.tracking().replace(learning_error_limit=limit), 3)
        res = ctrl.step(q, qdot, x, x - err * u, np.zeros(3), 0.002, 1.0)
        runs[(limit, err)] = ([w.copy() for w in ctrl.parameters()], res.qdot)
    for a, b in zip(runs[(0.01, 0.15)][0], runs[(0.0, 0.01)][0]):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-15)
    limited, full = runs[(0.01, 0.15)][0], runs[(0.0, 0.15)][0]
    assert any(not np.allclose(a, b) for a, b in zip(limited, full))
    np.testing.assert_array_equal(runs[(0.01, 0.15)][1], runs[(0.0, 0.15)][1])


def test_limit_is_checked():
    with pytest.raises(ValueError, match='learning_error_limit'):
        ControllerConfig.tracking().replace(learning_error_limit=-1.0)
