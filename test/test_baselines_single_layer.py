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
    with pytest.raises(ValueError, match='normalisation'):
        SingleLayerController(normalisation=-1.0)


def test_normalised_step_bounds_the_change_of_the_predicted_velocity():
    # |dJ_hat qdot| <= g |r|^2 |dx| / (1 + kappa g |r|^2) < |dx| / kappa, r = kron(qdot, phi),
    # for any step size (a 60 Hz pose: dt = 1/60 s, a large gain); kappa = 0: the plain step.
    q, qdot = HOME_Q3 + 0.1, np.array([0.3, -0.2, 0.4])
    dx = np.array([2e-3, -1e-3, 1.5e-3])
    change = {}
    for kappa in (10.0, 0.0):
        ctrl = SingleLayerController(ControllerConfig.tracking(), adaptation_gain=1000.0,
                                     normalisation=kappa)
        J0 = ctrl.jacobian(q)
        ctrl.step(q, qdot, np.zeros(3), -dx, np.zeros(3), 1.0 / 60.0, 0.0)
        change[kappa] = np.linalg.norm((ctrl.jacobian(q) - J0) @ qdot)
    assert 0.0 < change[10.0] < np.linalg.norm(dx) / 10.0
    assert change[0.0] > 10.0 * change[10.0]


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
