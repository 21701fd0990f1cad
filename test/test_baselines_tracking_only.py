"""A5 deep network learning from the tracking error only (back-propagated eq25)."""

from core_support import (closed_loop, perturbed_weights, Q0, sigma_floor_step,
                          teacher_network)
import numpy as np
import pytest

from dlc_ros.core.baselines.tracking_only import TrackingOnlyDeepController
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.pipeline import Step


def test_lower_layer_rates_are_the_gradient_of_e_j_qdot():
    # With beta = 0 every layer below the output moves along
    # d(E^T J_hat(q) qdot)/dW (eq25 for layer n-1, its back-propagation below).
    cfg = ControllerConfig.tracking(beta_tracking_input=0.0, eta=1.0, eta_mode='per_second',
                                    weight_step='euler')
    ctrl = TrackingOnlyDeepController(cfg)
    net = ctrl.network
    rng = np.random.default_rng(4)
    q, qdot, E = Q0, rng.normal(size=3), rng.normal(size=3)
    s = Step()
    s.cache, s.E, s.qdot, s.dt_learn = net.forward(q), E, qdot, 1e-3
    dt = s.dt_learn
    new = ctrl.learn(s)

    def f(weights):
        saved = net.W
        net.W = weights
        val = E @ net.jacobian(q) @ qdot
        net.W = saved
        return val

    for i in range(net.num_layers - 1):
        rate = (new[i] - net.W[i]) / dt
        D = rng.normal(size=rate.shape)
        h = 1e-6
        plus = [w + h * D if j == i else w for j, w in enumerate(net.W)]
        minus = [w - h * D if j == i else w for j, w in enumerate(net.W)]
        fd = (f(plus) - f(minus)) / (2 * h)
        np.testing.assert_allclose(np.vdot(rate, D), fd, rtol=1e-6, atol=1e-10)


def test_learning_beats_the_frozen_network_on_the_teacher_problem():
    teacher = teacher_network()
    start = perturbed_weights(teacher, 0.3)
    results = {}
    for learning in (True, False):
        ctrl = TrackingOnlyDeepController(ControllerConfig.tracking())
        ctrl.network.set_weights(start)
        ctrl.learning_enabled = learning
        results[learning] = closed_loop(ctrl, teacher.jacobian, laps=3 if learning else 1,
                                        period=8.0)
    assert results[True]['rms'][-1] < 0.4 * results[False]['rms'][0]
    assert results[True]['rms'][-1] < 0.4 * results[True]['rms'][0]
    assert results[True]['statuses'] == {'OK'}


def test_save_and_load_round_trip(tmp_path):
    a = TrackingOnlyDeepController(ControllerConfig.tracking(init_seed=1))
    b = TrackingOnlyDeepController(ControllerConfig.tracking(init_seed=2))
    a.save(tmp_path / 'w.npz')
    b.load(tmp_path / 'w.npz')
    np.testing.assert_array_equal(a.jacobian(Q0), b.jacobian(Q0))


@pytest.mark.parametrize('joints', [3, 7])
def test_sigma_floor_raises_the_smallest_singular_value_like_the_deep_controller(joints):
    """
    eqP1 in A5: with no error to learn from, only the barrier moves the weights, up in sigma.

    As in the deep controller (test_core_region_error_limit), sigma_min moves at first
    order and the other singular values hardly do, also on a 7-joint arm.
    """
    change = sigma_floor_step(TrackingOnlyDeepController, joints)
    assert np.all(change[0.0][0] == 0.0) and not any(change[0.0][1])  # zero error and qdot
    moved = change[10.0][0]
    assert moved[-1] > 0.0
    assert moved[-1] > 10.0 * np.max(np.abs(moved[:-1])), moved
    n = len(change[10.0][1])                      # only the tracking layers, as the deep one
    assert change[10.0][1] == [False] * (n - 2) + [True, True]
