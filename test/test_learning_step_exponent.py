"""
eqB6 (``learning_step_exponent`` p): a step longer than control_period learns (T_s/dt)^p less.

The factor must scale the learning time of a long step and nothing else:
the deep controller's and A5's weights after one step with p > 0 and
dt = 8 T_s equal those of p = 0 with eta / 8^p (the same laws, the same
direction, the same eqB2 bound per unit of learning time), a step of T_s
or shorter is not scaled at all, and p = 0 is today's step bit for bit.
"""

from core_support import perturbed_weights, Q0, teacher_network
import numpy as np
import pytest

from dlc_ros.core.baselines.tracking_only import TrackingOnlyDeepController
from dlc_ros.core.config import ConfigError, ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.update_laws import step_length_factor

T_S = 0.002


def test_factor_values():
    assert step_length_factor(8 * T_S, T_S, 0.0) == 1.0
    assert step_length_factor(T_S, T_S, 2.0) == 1.0
    assert step_length_factor(0.5 * T_S, T_S, 2.0) == 1.0      # never scaled up
    assert step_length_factor(8 * T_S, T_S, 2.0) == pytest.approx(1 / 64)
    assert step_length_factor(8 * T_S, T_S, 2.3) == pytest.approx(8 ** -2.3)
    assert step_length_factor(16 * T_S, T_S, 2.0) < step_length_factor(8 * T_S, T_S, 2.0)


def _after_one_step(cls, dt, **changes):
    cfg = ControllerConfig.tracking(core_kernel='numpy', alpha_module_input=300.0,
                                    alpha_module_output=300.0, alpha_tracking_input=300.0,
                                    alpha_tracking_output=300.0, beta_module_input=0.01,
                                    beta_module_output=0.01, beta_tracking_input=0.01,
                                    beta_tracking_output=0.01,
                                    **changes)
    ctrl = cls(cfg)
    ctrl.network.set_weights(perturbed_weights(teacher_network(), 0.2))
    ctrl.reset(np.zeros(3))
    x = np.array([0.004, -0.003, 0.002])
    res = ctrl.step(Q0, np.array([0.3, -0.2, 0.4]), x, np.zeros(3), np.array([0.05, 0.0, 0.02]),
                    dt, 0.0)
    assert res.ok and res.learning_applied, res.reason
    return [a.copy() for a in ctrl.parameters()]


@pytest.mark.parametrize('cls', [DeepJacobianController, TrackingOnlyDeepController])
def test_a_long_step_learns_as_with_eta_scaled_by_the_factor(cls):
    before = [a.copy() for a in _after_one_step(cls, T_S, eta=0.0)]   # eta 0: no learning
    scaled = _after_one_step(cls, 8 * T_S, learning_step_exponent=2.0)
    same = _after_one_step(cls, 8 * T_S, eta=0.01 / 64)
    plain = _after_one_step(cls, 8 * T_S)
    moved = 0
    for b, s, r, p in zip(before, scaled, same, plain):
        np.testing.assert_allclose(s, r, rtol=1e-12, atol=1e-15)
        if np.any(p != b):
            moved += 1
            # the factor really slows the long step: it moves 1/64 as far to first order
            assert np.linalg.norm(s - b) < 0.1 * np.linalg.norm(p - b)
    assert moved >= 2


@pytest.mark.parametrize('cls', [DeepJacobianController, TrackingOnlyDeepController])
@pytest.mark.parametrize('dt', [0.5 * T_S, T_S])
def test_steps_up_to_the_control_period_are_not_scaled(cls, dt):
    for a, b in zip(_after_one_step(cls, dt, learning_step_exponent=3.0),
                    _after_one_step(cls, dt)):
        np.testing.assert_array_equal(a, b)


def test_exponent_range_is_checked():
    with pytest.raises(ConfigError):
        ControllerConfig.tracking(learning_step_exponent=-1.0).validate()
    with pytest.raises(ConfigError):
        ControllerConfig.tracking(learning_step_exponent=5.0).validate()
