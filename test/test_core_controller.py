"""DeepJacobianController step: status vocabulary, safety factors, guards."""

import numpy as np
import pytest

from dlc_ros.core import controller as controller_module
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.core.safety import damped_pinv, scale_to_velocity_limit

Q = np.array([0.3, -0.8, 1.0])
QDOT = np.array([0.05, -0.02, 0.03])
X = np.array([0.1, -0.2, 0.3])
DT = 0.002


def _args(**kw):
    a = dict(q=Q, qdot=QDOT, x=X + 0.004, x_d=X, xdot_d=np.array([0.01, 0.0, -0.01]),
             dt=DT, t=1.0)
    a.update(kw)
    return a


def _snapshot(ctrl):
    return [w.copy() for w in ctrl.network.arrays()], ctrl.x_hat.copy()


def _same(a, b):
    return all(np.array_equal(x, y) for x, y in zip(a[0], b[0])) and np.array_equal(a[1], b[1])


@pytest.mark.parametrize('variant', ['region', 'tracking'])
def test_ok_step_fields_and_learning_state_layout(variant):
    ctrl = DeepJacobianController(ControllerConfig(variant=variant))
    ctrl.reset(X)
    J_before = ctrl.jacobian(Q)
    res = ctrl.step(**_args())
    assert res.ok and res.status in ('OK', 'WARN')
    assert res.qdot.shape == (3,) and np.all(np.isfinite(res.qdot))
    assert res.jacobian.shape == (3, 3) and res.estimated_errors.shape == (2, 3)
    assert res.potentials.shape == (3,) and res.weight_norms.shape == (6,)
    np.testing.assert_allclose(res.tracking_error, [0.004, 0.004, 0.004])
    assert len(ctrl.learning_state_labels()) == len(res.learning_state())
    np.testing.assert_allclose(res.jacobian, J_before)     # control used pre-update weights
    assert not np.allclose(ctrl.jacobian(Q), J_before)       # and learning then changed them


@pytest.mark.parametrize('field', ['q', 'qdot', 'x', 'x_d', 'xdot_d', 't'])
@pytest.mark.parametrize('bad', [np.nan, np.inf])
def test_non_finite_input_gives_zero_error_and_changes_nothing(field, bad):
    ctrl = DeepJacobianController()
    ctrl.reset(X)
    ctrl.step(**_args())
    before = _snapshot(ctrl)
    value = _args()[field]
    value = bad if np.isscalar(value) else np.where(np.arange(value.size) == 1, bad, value)
    res = ctrl.step(**_args(**{field: value}))
    assert not res.ok and res.status == 'ERROR' and 'non-finite' in res.reason
    assert np.array_equal(res.qdot, np.zeros(3))
    assert _same(before, _snapshot(ctrl))
    assert ctrl.step(**_args()).ok                  # not latched: valid input resumes


@pytest.mark.parametrize('dt', [0.0, -0.001, np.nan])
def test_bad_dt_is_an_error(dt):
    ctrl = DeepJacobianController()
    res = ctrl.step(**_args(dt=dt))
    assert res.status == 'ERROR' and np.array_equal(res.qdot, np.zeros(3))


def test_wrong_shape_is_an_error_not_an_exception():
    res = DeepJacobianController().step(**_args(q=np.zeros(4)))
    assert res.status == 'ERROR' and 'shape' in res.reason


def test_damped_pinv_only_near_singularity():
    rng = np.random.default_rng(0)
    U, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    for s_min, damped_expected in [(0.5, False), (0.021, False), (0.019, True), (1e-4, True),
                                   (0.0, True)]:
        J = U @ np.diag([0.8, 0.4, s_min]) @ V.T
        P, s, damped = damped_pinv(J, 0.02, 0.02)
        assert damped is damped_expected
        if not damped:
            np.testing.assert_allclose(P, np.linalg.pinv(J), rtol=1e-9, atol=1e-12)
        else:
            assert np.linalg.norm(P, 2) <= 1.0 / (2 * 0.02 * np.sqrt(1 - (s_min / 0.02) ** 2))\
                + 1e-9 or s_min > 0.01
            assert np.all(np.isfinite(P))
    # Continuous at the threshold.
    P_above = damped_pinv(U @ np.diag([0.8, 0.4, 0.02 + 1e-12]) @ V.T, 0.02, 0.02)[0]
    P_below = damped_pinv(U @ np.diag([0.8, 0.4, 0.02 - 1e-12]) @ V.T, 0.02, 0.02)[0]
    np.testing.assert_allclose(P_above, P_below, rtol=1e-6)


def test_controller_damps_when_columns_coincide():
    ctrl = DeepJacobianController()
    ctrl.reset(X)
    assert not ctrl.step(**_args()).damped
    w = ctrl.network.get_weights()
    for name in w:
        if not name.startswith('Wo'):
            w[name][2] = w[name][1]               # column 3 network == column 2 network
    ctrl.network.set_weights(w)
    res = ctrl.step(**_args())
    assert res.damped and res.ok and res.status == 'WARN' and 'singular' in res.reason
    assert np.all(np.isfinite(res.qdot)) and res.cond > 1e6


def test_velocity_limit_scales_the_whole_vector():
    v, scaled = scale_to_velocity_limit(np.array([2.0, -1.0, 0.5]), 1.0)
    assert scaled and np.allclose(v, [1.0, -0.5, 0.25])
    cfg = ControllerConfig.tracking()
    free = DeepJacobianController(cfg.replace(max_joint_velocity=100.0))
    lim = DeepJacobianController(cfg.replace(max_joint_velocity=0.05))
    for c in (free, lim):
        c.reset(X)
    big = _args(x=X + 0.05)
    r_free, r_lim = free.step(**big), lim.step(**big)
    assert not r_free.velocity_scaled and r_lim.velocity_scaled
    assert np.isclose(np.max(np.abs(r_lim.qdot)), 0.05)
    np.testing.assert_allclose(r_lim.qdot / np.linalg.norm(r_lim.qdot),
                               r_free.qdot / np.linalg.norm(r_free.qdot), rtol=1e-9)


def test_learning_disabled_freezes_weights_but_observers_run():
    ctrl = DeepJacobianController(ControllerConfig.tracking())
    ctrl.reset(X)
    ctrl.learning_enabled = False
    w0, xh0 = _snapshot(ctrl)
    res = ctrl.step(**_args())
    w1, xh1 = _snapshot(ctrl)
    assert res.ok and not res.learning_applied
    assert all(np.array_equal(a, b) for a, b in zip(w0, w1))
    assert not np.array_equal(xh0, xh1)
    ctrl.learning_enabled = True
    assert ctrl.step(**_args()).learning_applied
    assert not all(np.array_equal(a, b) for a, b in zip(w1, ctrl.network.arrays()))


def test_region_variant_does_not_adapt_tracking_layers_inside_the_bound():
    """Delta xi = 0 for |dx_i| < b, so eq25/eq261 (gradient and leakage) vanish."""
    ctrl = DeepJacobianController(ControllerConfig(variant='region'))
    ctrl.reset(X)
    W3, W4 = ctrl.network.W[2].copy(), ctrl.network.W[3].copy()
    ctrl.step(**_args(x=X + 0.0005))
    assert np.array_equal(W3, ctrl.network.W[2]) and np.array_equal(W4, ctrl.network.W[3])
    ctrl.step(**_args(x=X + 0.003))
    assert not np.array_equal(W4, ctrl.network.W[3])


def test_weight_divergence_guard_latches_and_keeps_last_good_weights(monkeypatch):
    # the patch is in the numpy step (test_core_kernels: the compiled step's guards)
    ctrl = DeepJacobianController(ControllerConfig.tracking(core_kernel='numpy'))
    ctrl.reset(X)
    ctrl.step(**_args())
    before = _snapshot(ctrl)
    real = controller_module.bounded_step

    def exploding(net, *args, **kwargs):
        return [10.0 * w for w in real(net, *args, **kwargs)]
    monkeypatch.setattr(controller_module, 'bounded_step', exploding)
    ctrl.set_config(ctrl.config.replace(weight_norm_limit=20.0))
    res = ctrl.step(**_args())
    assert res.status == 'ERROR' and 'weight_norm_limit' in res.reason and 'rejected' in res.reason
    assert np.array_equal(res.qdot, np.zeros(3)) and _same(before, _snapshot(ctrl))
    monkeypatch.setattr(controller_module, 'bounded_step', real)
    again = ctrl.step(**_args())
    assert again.status == 'ERROR' and 'latched' in again.reason
    ctrl.clear_fault()
    assert ctrl.step(**_args()).ok


def test_weights_over_the_limit_before_the_step_stop_the_controller():
    ctrl = DeepJacobianController()
    ctrl.reset(X)
    ctrl.network.W[1] *= 1e4
    res = ctrl.step(**_args())
    assert res.status == 'ERROR' and 'W2' in res.reason
    assert np.array_equal(res.qdot, np.zeros(3))


def test_command_norm_guard():
    ctrl = DeepJacobianController(ControllerConfig.tracking(command_norm_limit=1e-6))
    ctrl.reset(X)
    res = ctrl.step(**_args())
    assert res.status == 'ERROR' and 'command_norm_limit' in res.reason
    assert np.array_equal(res.qdot, np.zeros(3))


def test_non_finite_weight_update_is_rejected(monkeypatch):
    ctrl = DeepJacobianController(ControllerConfig(core_kernel='numpy'))   # patched: numpy
    ctrl.reset(X)
    before = _snapshot(ctrl)

    def poisoned(net, *args, **kwargs):
        return [np.full_like(w, np.nan) for w in net.arrays()]
    monkeypatch.setattr(controller_module, 'bounded_step', poisoned)
    res = ctrl.step(**_args())
    assert res.status == 'ERROR' and 'non-finite' in res.reason
    assert np.array_equal(res.qdot, np.zeros(3)) and _same(before, _snapshot(ctrl))


def test_long_dt_is_clamped_for_learning_with_a_warning():
    ctrl = DeepJacobianController()
    ctrl.reset(X)
    res = ctrl.step(**_args(dt=0.5))
    assert res.ok and res.status == 'WARN' and 'max_step_dt' in res.reason


def test_structural_settings_are_read_only():
    from dlc_ros.core.config import ConfigError
    ctrl = DeepJacobianController()
    with pytest.raises(ConfigError, match='hidden_sizes'):
        ctrl.set_config(ctrl.config.replace(hidden_sizes=(8, 8)))
    ctrl.set_config(ctrl.config.replace(kp_final=5.0))
    assert ctrl.config.kp_final == 5.0


def test_reset_with_bad_x_is_not_applied_and_next_step_resets():
    ctrl = DeepJacobianController()
    assert ctrl.reset(X)
    assert not ctrl.reset(np.array([np.nan, 0.0, 0.0]))
    assert np.all(np.isfinite(ctrl.x_hat))
    res = ctrl.step(**_args(x=X + 0.01))
    assert res.ok
    assert np.max(np.abs(res.estimated_errors)) < 1e-3   # reset to this x, not X (1 cm)


@pytest.mark.parametrize('before', ['final', 'initial'])
def test_kp_ramp_starts_at_kp_ramp_start_time(before):
    """k_p = kp_before_ramp until kp_ramp_start_time, then the Section 4 cubic from k_0."""
    cfg = ControllerConfig(kp_ramp_start_time=15.0, kp_ramp_duration=20.0,
                           kp_before_ramp=before)
    ctrl = DeepJacobianController(cfg)
    ctrl.reset(X)
    held = cfg.kp_final if before == 'final' else cfg.kp_initial
    assert ctrl.step(**_args(t=10.0)).kp == pytest.approx(held)
    assert ctrl.step(**_args(t=15.0)).kp == pytest.approx(cfg.kp_initial)
    assert ctrl.step(**_args(t=25.0)).kp == pytest.approx(0.5 * (cfg.kp_initial + cfg.kp_final))
    assert ctrl.step(**_args(t=35.0)).kp == pytest.approx(cfg.kp_final)
    plan_clock = DeepJacobianController(ControllerConfig(kp_ramp_duration=20.0))
    plan_clock.reset(X)
    assert plan_clock.step(**_args(t=25.0)).kp == pytest.approx(cfg.kp_final)
