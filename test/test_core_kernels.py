"""
The compiled core step (core_kernel numba, dlc_ros.core.kernels) against the numpy reference.

Two controllers, one per kernel, get the same inputs each step (a closed
loop on core_support's teacher plant driven by the numpy one's command);
every field of every StepResult, the weights and the observers must agree
to round-off (about 1e-12) over 300 steps, for deep_tracking and
deep_region (the experiment's settings and the paper's), the Euler and the
bounded weight step, eqP1, the error limits, tanh, learning off, a jittery
dt with a clamped step, and A0.  The error paths (the kernel hands them to
the numpy step) must give the numpy results and latches, no step may
compile (every signature exists after construction), a result (or an array
of it) kept by the caller must keep its values while the others are
reused, and without numba the package runs numpy.
"""

import subprocess
import sys

from core_support import DT, lemniscate, perturbed_weights, Q0, teacher_network
import numpy as np
import pytest

from dlc_ros import experiment_config
from dlc_ros.core import compiled_step
from dlc_ros.core.baselines.known_jacobian import KnownJacobianController
from dlc_ros.core.config import ConfigError, ControllerConfig
from dlc_ros.core.controller import DeepJacobianController

NUMBA = compiled_step.numba_problem()
needs_numba = pytest.mark.skipif(bool(NUMBA), reason=NUMBA)
STEPS = 300
RTOL, ATOL = 1e-10, 1e-12

FIELDS = ('qdot', 'jacobian', 'tracking_error', 'estimated_errors', 'kp', 'potentials',
          'weight_norms')
FLAGS = ('ok', 'status', 'reason', 'damped', 'velocity_scaled', 'learning_applied')


def _config(name, **changes):
    if name in ('experiment_region', 'experiment_tracking'):
        cfg = experiment_config.controller_config(name.split('_')[1])
    elif name == 'tracking':
        cfg = ControllerConfig.tracking(kp_ramp_duration=0.1)
    else:
        cfg = ControllerConfig(kp_ramp_duration=0.1)
    return cfg.replace(**changes)


DEEP_CASES = {
    'experiment_tracking': ('experiment_tracking', {}),
    'experiment_region': ('experiment_region', {}),
    'paper_region_euler': ('region', dict(weight_step='euler')),
    'paper_tracking_bounded': ('tracking', dict(weight_rate_limit=0.05,
                                                alpha_tracking_output=50.0)),
    'eqP1_kappa_error_limit': ('tracking', dict(jacobian_sigma_floor=0.5,
                                                learning_gain_limit=0.16,
                                                learning_error_limit=0.002)),
    'eqP1_euler_region_limit': ('region', dict(jacobian_sigma_floor=0.5, weight_step='euler',
                                               region_error_limit=0.01)),
    'damped_scaled': ('region', dict(damping_sigma_threshold=5.0, max_joint_velocity=0.05)),
    'tanh': ('tracking', dict(activation='tanh')),
    'tracking_boundary_layer': ('tracking', dict(robust_boundary_layer=0.003, ks=0.03)),
    'tracking_layer_steps': ('tracking', dict(robust_boundary_layer=0.0001, ks=0.03,
                                              robust_layer_steps=40.0)),
    # eqB6 on every step: DT = 4 control periods (update_laws.step_length_factor)
    'tracking_step_exponent': ('tracking', dict(learning_step_exponent=2.3,
                                                control_period=0.0005,
                                                alpha_tracking_output=50.0)),
    'tracking_modules_off_per_second': ('tracking', dict(estimated_error_learning=False,
                                                         eta_mode='per_second', eta=2.0)),
}


def _pair(make):
    """Return (numpy controller, numba controller) from make(core_kernel)."""
    ref, fast = make('numpy'), make('numba')
    assert ref.core_kernel == 'numpy' and fast.core_kernel == 'numba'
    return ref, fast


def _same_result(a, b, where):
    for name in FLAGS:
        assert getattr(a, name) == getattr(b, name), (where, name)
    for name in FIELDS:
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=RTOL, atol=ATOL,
                                   err_msg=f'{where}: {name}')
    # cond: sigma_max / sigma_min is known to eps cond relative; its inverse to eps
    np.testing.assert_allclose(1.0 / b.cond, 1.0 / a.cond, rtol=RTOL, atol=ATOL,
                               err_msg=f'{where}: 1 / cond')


def _drive(ref, fast, steps, jacobian, dts=None, on_step=None):
    """Step both on the same inputs (the numpy command drives the plant); compare each step."""
    q, qdot, x = Q0.copy(), np.zeros(3), np.array([0.004, -0.003, 0.002])
    ref.reset(np.zeros(3))
    fast.reset(np.zeros(3))
    t = 0.0
    for i in range(steps):
        dt = DT if dts is None else dts[i]
        x_d, xdot_d = lemniscate(t, 2.0)
        a = ref.step(q, qdot, x, x_d, xdot_d, dt, t)
        b = fast.step(q, qdot, x, x_d, xdot_d, dt, t)
        assert a.ok, a.reason
        _same_result(a, b, f'step {i}')
        for wa, wb in zip(ref.parameters(), fast.parameters()):
            np.testing.assert_allclose(wb, wa, rtol=RTOL, atol=ATOL, err_msg=f'step {i}')
        if on_step is not None:
            on_step(a)
        qdot = a.qdot
        x = x + DT * (jacobian(q) @ qdot)
        q = q + DT * qdot
        t += dt
    return a


@needs_numba
@pytest.mark.parametrize('case', sorted(DEEP_CASES))
def test_deep_kernel_gives_the_numpy_step(case):
    base, changes = DEEP_CASES[case]
    cfg = _config(base, **changes)
    teacher = teacher_network()
    weights = perturbed_weights(teacher, 0.2)

    def make(kernel):
        ctrl = DeepJacobianController(cfg.replace(core_kernel=kernel))
        ctrl.network.set_weights(weights)
        return ctrl

    ref, fast = _pair(make)
    floor_steps = []
    if cfg.jacobian_sigma_floor > 0.0:
        def on_step(res):
            s_min = np.linalg.svd(res.jacobian, compute_uv=False)[-1]
            floor_steps.append(s_min < cfg.jacobian_sigma_floor)
    else:
        on_step = None
    _drive(ref, fast, STEPS, teacher.jacobian, on_step=on_step)
    np.testing.assert_allclose(fast.x_hat, ref.x_hat, rtol=RTOL, atol=ATOL)
    assert fast._fast.calls == STEPS and fast._fast.fallbacks == 0
    if case.startswith('eqP1'):       # eqP1 did act (its kernel was exercised)
        assert sum(floor_steps) > STEPS // 2


@needs_numba
def test_deep_kernel_with_jittery_dt_and_a_clamped_step_and_learning_off():
    cfg = _config('experiment_tracking')
    teacher = teacher_network()
    weights = perturbed_weights(teacher, 0.2)
    dts = DT * (1.0 + 0.4 * np.sin(np.arange(STEPS)))
    dts[100] = 0.08                   # > max_step_dt: learning clamps it (WARN)

    def make(kernel):
        ctrl = DeepJacobianController(cfg.replace(core_kernel=kernel))
        ctrl.network.set_weights(weights)
        return ctrl

    ref, fast = _pair(make)
    _drive(ref, fast, STEPS // 2, teacher.jacobian, dts)
    ref.learning_enabled = fast.learning_enabled = False
    last = _drive(ref, fast, STEPS // 2, teacher.jacobian, dts[STEPS // 2:])
    assert not last.learning_applied
    assert fast._fast.fallbacks == 0


@needs_numba
def test_oracle_kernel_gives_the_numpy_step():
    teacher = teacher_network()
    cfg = ControllerConfig.tracking()

    def make(kernel):
        calls = [0]

        def jacobian(q):              # every third step near-singular: damped, scaled
            calls[0] += 1
            # teacher.jacobian returns a transposed view: the kernel gets a C-order copy
            return teacher.jacobian(q) * (0.05 if calls[0] % 3 == 0 else 1.0)
        return KnownJacobianController(cfg.replace(core_kernel=kernel), 3, 3,
                                       jacobian_fn=jacobian)

    ref, fast = _pair(make)
    damped = []
    _drive(ref, fast, STEPS, teacher.jacobian, on_step=lambda r: damped.append(r.damped))
    assert fast._fast.calls == STEPS and fast._fast.fallbacks == 0
    assert 0 < sum(damped) < STEPS    # both branches of the pseudo-inverse ran


def _error_cases():
    x, xd, v = np.zeros(3), np.zeros(3), np.zeros(3)
    return [
        ('non-finite q', (np.array([np.nan, 0.0, 0.0]), v, x, xd, v, DT, 0.0)),
        ('dt <= 0', (Q0, v, x, xd, v, 0.0, 0.0)),
        ('wrong shape', (Q0[:2], v, x, xd, v, DT, 0.0)),
        ('list inputs', (Q0.tolist(), [0, 0, 0], [0.01, 0, 0], xd, v, DT, 0)),
        ('non-finite t', (Q0, v, x, xd, v, DT, np.inf)),
    ]


@needs_numba
@pytest.mark.parametrize('kind', ['deep', 'oracle'])
def test_error_paths_give_the_numpy_results(kind):
    teacher = teacher_network()

    def make(kernel, **changes):
        cfg = ControllerConfig.tracking(core_kernel=kernel, **changes)
        if kind == 'deep':
            return DeepJacobianController(cfg)
        return KnownJacobianController(cfg, 3, 3, jacobian_fn=teacher.jacobian)

    ref, fast = _pair(make)
    ref.reset(np.zeros(3))
    fast.reset(np.zeros(3))
    for what, args in _error_cases():
        _same_result(ref.step(*args), fast.step(*args), what)
    # a command over command_norm_limit latches, in both, with the same reason
    ref, fast = make('numpy', command_norm_limit=1e-6), make('numba', command_norm_limit=1e-6)
    for ctrl in (ref, fast):
        ctrl.reset(np.zeros(3))
    args = (Q0, np.zeros(3), np.full(3, 0.01), np.zeros(3), np.zeros(3), DT, 0.0)
    a, b = ref.step(*args), fast.step(*args)
    _same_result(a, b, 'command norm')
    assert not a.ok and ref.fault == fast.fault != ''
    _same_result(ref.step(*args), fast.step(*args), 'latched')
    if kind == 'deep':                # nothing committed: observers and weights kept
        np.testing.assert_array_equal(fast.x_hat, ref.x_hat)


@needs_numba
def test_deep_weights_over_the_limit_latch_as_numpy():
    teacher = teacher_network()
    weights = perturbed_weights(teacher, 0.2)
    results = []
    for kernel in ('numpy', 'numba'):
        ctrl = DeepJacobianController(ControllerConfig(core_kernel=kernel, weight_norm_limit=5.0))
        ctrl.network.set_weights(weights)
        ctrl.reset(np.zeros(3))
        results.append(ctrl.step(Q0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), DT,
                                 0.0))
        assert ctrl.fault
    _same_result(*results, 'weight norm')


@needs_numba
def test_no_step_compiles_whatever_the_inputs_layout():
    from dlc_ros.core import kernels
    teacher = teacher_network()
    deep = DeepJacobianController(ControllerConfig.tracking(core_kernel='numba'))
    oracle = KnownJacobianController(ControllerConfig.tracking(core_kernel='numba'), 3, 3,
                                     jacobian_fn=lambda q: np.asfortranarray(teacher.jacobian(q)))
    entries = (kernels.deep_entry, kernels.oracle_entry, kernels.deep_step, kernels.oracle_step)
    before = [len(f.signatures) for f in entries]
    ro = np.zeros(3)
    ro.flags.writeable = False
    strided = np.zeros(6)[::2]
    # weights that are not the kernels' type (Fortran order, read-only) are copied
    deep.set_parameters([np.asfortranarray(w) for w in deep.parameters()])
    deep.parameters()[0].flags.writeable = False
    for ctrl in (deep, oracle):
        ctrl.reset(np.zeros(3))
        for args in ((Q0, ro, strided, ro, ro, DT, 0.0), (list(Q0), [0, 0, 0], ro, ro, ro, 1, 0),
                     (Q0, ro, ro, strided, ro, np.float32(DT), np.float64(0.1))):
            assert ctrl.step(*args).ok
    after = [len(f.signatures) for f in entries]
    assert after == before and deep._fast.fallbacks == 0 and oracle._fast.fallbacks == 0


@needs_numba
@pytest.mark.parametrize('kind', ['deep', 'oracle'])
def test_results_are_reused_only_when_nobody_holds_them(kind):
    teacher = teacher_network()
    cfg = ControllerConfig.tracking(core_kernel='numba')
    ctrl = (DeepJacobianController(cfg) if kind == 'deep' else
            KnownJacobianController(cfg, 3, 3, jacobian_fn=teacher.jacobian))
    ctrl.reset(np.zeros(3))
    kept, views = [], []
    for i in range(40):
        x_d, xdot_d = lemniscate(i * DT, 2.0)
        res = ctrl.step(Q0 + 0.01 * np.sin(i), np.full(3, 0.01 * i), np.zeros(3), x_d,
                        xdot_d, DT, i * DT)
        assert res.ok, res.reason
        if i % 5 == 0:                # the result kept
            kept.append((res, res.qdot.copy(), res.kp, res.tracking_error.copy()))
        elif i % 5 == 1:              # only an array of it kept
            views.append((res.tracking_error, res.tracking_error.copy()))
        del res
    for res, qdot, kp, err in kept:
        np.testing.assert_array_equal(res.qdot, qdot)
        np.testing.assert_array_equal(res.tracking_error, err)
        assert res.kp == kp
    for view, values in views:
        np.testing.assert_array_equal(view, values)
    assert len({id(r[0]) for r in kept}) == len(kept)
    kept.clear()
    views.clear()
    for i in range(12):               # nothing kept now: every step reuses a ring result
        ring = {id(r) for r in ctrl._fast._ring}     # alive in the ring: ids are unique
        res = ctrl.step(Q0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), DT, 0.1)
        assert res.ok and id(res) in ring
        del res


def test_without_numba_auto_runs_numpy_and_numba_is_refused(monkeypatch):
    monkeypatch.setattr(compiled_step, 'numba_problem', lambda: 'numba does not import (test)')
    ctrl = DeepJacobianController(ControllerConfig(core_kernel='auto'))
    assert ctrl.core_kernel == 'numpy' and 'does not import' in ctrl.core_kernel_note
    with pytest.raises(ConfigError, match='core_kernel = numba: numba does not import'):
        DeepJacobianController(ControllerConfig(core_kernel='numba'))
    with pytest.raises(ConfigError, match='core_kernel'):
        ControllerConfig(core_kernel='fortran').validate()


def test_the_package_runs_numpy_where_numba_does_not_import():
    code = ('import sys; sys.modules["numba"] = None\n'
            'import numpy as np\n'
            'from dlc_ros.core.controller import DeepJacobianController\n'
            'ctrl = DeepJacobianController()\n'
            'ctrl.reset(np.zeros(3))\n'
            'r = ctrl.step(np.ones(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), '
            '0.002, 0.0)\n'
            'print(ctrl.core_kernel, r.ok, ctrl.core_kernel_note)\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120, check=True).stdout
    assert out.startswith('numpy True numba does not import'), out


def test_core_kernel_is_read_only_at_run_time():
    ctrl = DeepJacobianController(ControllerConfig(core_kernel='numpy'))
    with pytest.raises(ConfigError, match='core_kernel is read-only'):
        ctrl.set_config(ctrl.config.replace(core_kernel='auto'))
    assert ctrl.core_kernel == 'numpy'


def test_subclasses_and_other_controllers_run_numpy():
    from dlc_ros.core.baselines.frozen_network import FrozenNetworkController
    ctrl = FrozenNetworkController(ControllerConfig(core_kernel='auto'))
    assert ctrl.core_kernel == 'numpy' and 'no compiled step' in ctrl.core_kernel_note


@needs_numba
def test_weights_set_from_the_kernels_own_arrays_in_another_order():
    ref, fast = _pair(lambda kernel: DeepJacobianController(
        ControllerConfig.tracking(core_kernel=kernel)))
    for ctrl in (ref, fast):
        ctrl.reset(np.zeros(3))
        ctrl.step(Q0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), DT, 0.0)
    # W2 and W3 have the same shape: hand them back swapped, as the kernel's own views
    for ctrl in (ref, fast):
        p = ctrl.parameters()
        ctrl.set_parameters([p[0], p[2], p[1]] + p[3:])
    expected = [np.array(a) for a in ref.parameters()]
    args = (Q0, np.full(3, 0.01), np.zeros(3), np.zeros(3), np.zeros(3), DT, 0.01)
    _same_result(ref.step(*args), fast.step(*args), 'swapped layers')
    assert fast._fast.fallbacks == 0
    for a, b in zip(ref.parameters(), fast.parameters()):
        np.testing.assert_allclose(b, a, rtol=RTOL, atol=ATOL)
    assert not all(np.array_equal(a, b) for a, b in zip(expected, ref.parameters()))
