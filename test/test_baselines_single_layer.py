"""A3 single-layer network per column (Lyu & Cheah 2020 style), Lyapunov update."""

from baselines_support import HOME_Q3, home_dataset, ur5e_jacobian
from core_support import closed_loop
import numpy as np
import pytest

from dlc_ros.core.baselines.single_layer import SingleLayerController
from dlc_ros.core.config import ControllerConfig


def pretrained(**kwargs):
    ctrl = SingleLayerController(ControllerConfig.tracking(), **kwargs)
    residual = ctrl.fit(*home_dataset())
    return ctrl, residual


def test_fit_near_home_reproduces_the_jacobian_there():
    ctrl, residual = pretrained()
    assert residual < 1e-3
    J = ur5e_jacobian(HOME_Q3)
    assert np.linalg.norm(ctrl.jacobian(HOME_Q3) - J) < 0.01 * np.linalg.norm(J)


def test_features_and_update_shapes():
    ctrl = SingleLayerController(num_features=16)
    assert ctrl.features(HOME_Q3).shape == (16,)
    assert ctrl.features(HOME_Q3)[-1] == 1.0
    assert ctrl.W.shape == (3, 3, 16)
    with pytest.raises(ValueError, match='adaptation_gain'):
        SingleLayerController(adaptation_gain=0.0)


def test_learning_outside_the_fitted_region_beats_the_frozen_fit():
    frozen, _ = pretrained()
    frozen.learning_enabled = False
    bad = closed_loop(frozen, ur5e_jacobian, laps=1, period=4.0)
    ctrl, _ = pretrained()
    out = closed_loop(ctrl, ur5e_jacobian, laps=4, period=4.0)
    # A flipped adaptation sign gives about [72, 10, 1.5, 1.5] mm: both the
    # first-lap and the last-lap bounds catch it.
    assert out['rms'][0] < 0.2 * bad['rms'][0]
    assert out['rms'][-1] < 1.0e-3
    assert out['rms'][-1] < 0.05 * bad['rms'][0]
    assert out['rms'][-1] < 0.3 * out['rms'][0]
