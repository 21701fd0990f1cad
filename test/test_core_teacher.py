"""
Closed loop on the teacher problem (core_support.py): learning must help.

Each run is a few seconds (3 laps of an 8 s lemniscate at 2 ms), so the
module is marked slow.  The flipped-sign runs negate the error fed to every
update law's gradient part (leakage unchanged): they must do worse, which
shows these tests can fail.
"""

import numpy as np
import pytest

import core_support as cs
from dlc_ros.core import update_laws
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController

pytestmark = pytest.mark.slow
B = 0.001


def _run(cfg, perturbation, learn=True, laps=3, radius=0.05):
    teacher = cs.teacher_network()
    ctrl = DeepJacobianController(cfg)
    ctrl.network.set_weights(cs.perturbed_weights(teacher, perturbation))
    ctrl.learning_enabled = learn
    return cs.closed_loop(ctrl, teacher.jacobian, laps=laps, period=8.0, radius=radius)


@pytest.fixture
def flipped_laws(monkeypatch):
    """Negate the error in the gradient part of eq9/eq10/eq25/eq261."""
    inp, out = update_laws._input_step, update_laws._output_step
    monkeypatch.setattr(update_laws, '_input_step',
                        lambda W, Wo, zp, dz, qd, e, a, b: inp(W, Wo, zp, dz, qd, -e, a, b))
    monkeypatch.setattr(update_laws, '_output_step',
                        lambda Wo, z, dz, u, qd, e, a, b: out(Wo, z, dz, u, qd, -e, a, b))
    b_inp, b_out = update_laws._bounded_input_step, update_laws._bounded_output_step
    monkeypatch.setattr(update_laws, '_bounded_input_step',
                        lambda W, Wo, zp, dz, qd, e, *k: b_inp(W, Wo, zp, dz, qd, -e, *k))
    monkeypatch.setattr(update_laws, '_bounded_output_step',
                        lambda Wo, z, dz, u, qd, e, *k: b_out(Wo, z, dz, u, qd, -e, *k))


def _print(name, r):
    print(f'{name}: rms/lap {np.round(np.array(r["rms"]) * 1e3, 3)} mm, '
          f'max/lap {np.round(np.array(r["max"]) * 1e3, 3)} mm, '
          f'est rms/lap {np.round(r["est_rms"] * 1e3, 3).tolist()} mm, {r["statuses"]}')


def _worse_or_stopped(r, than):
    return 'ERROR' in r['statuses'] or not np.isfinite(r['rms'][-1]) or \
        r['rms'][-1] > 2.0 * than


def test_tracking_variant_learns_the_teacher_jacobian():
    cfg = ControllerConfig.tracking()                # paper: k_p = k_pl = 10, eta 0.01
    learn = _run(cfg, 0.3)
    frozen = _run(cfg, 0.3, learn=False)
    _print('tracking learn', learn)
    _print('tracking frozen', frozen)
    assert learn['statuses'] == {'OK'}
    assert learn['rms'][-1] < 0.4 * learn['rms'][0]
    assert learn['rms'][-1] < 0.4 * frozen['rms'][-1]
    for module in range(2):                          # eq9a/eq10a lower the estimated errors
        assert learn['est_rms'][-1, module] < 0.8 * learn['est_rms'][0, module]
        assert learn['est_rms'][-1, module] < 0.8 * frozen['est_rms'][-1, module]


def test_tracking_variant_with_flipped_laws_does_worse(flipped_laws):
    r = _run(ControllerConfig.tracking(core_kernel='numpy'), 0.3)   # the flip is in numpy's
    _print('tracking flipped', r)
    assert _worse_or_stopped(r, than=1.2e-3)        # correct laws: ~1.2 mm last lap


def test_region_variant_approaches_the_bound():
    cfg = ControllerConfig(kp_ramp_duration=4.0)
    learn = _run(cfg, 0.3)
    frozen = _run(cfg, 0.3, learn=False)
    _print('region learn', learn)
    _print('region frozen', frozen)
    assert learn['statuses'] == {'OK'}
    assert learn['max'][-1] < 2.0 * B                # every axis within 2 b on the last lap
    assert learn['max'][-1] < 0.7 * frozen['max'][-1]
    assert learn['rms'][-1] < 0.7 * frozen['rms'][-1]
    for module in range(2):                          # estimated errors settle nearer b_l
        assert learn['est_rms'][-1, module] < 0.9 * frozen['est_rms'][-1, module]


def test_region_variant_with_flipped_laws_does_worse(flipped_laws):
    r = _run(ControllerConfig(kp_ramp_duration=4.0, core_kernel='numpy'), 0.3)
    _print('region flipped', r)
    assert _worse_or_stopped(r, than=1.4e-3)


def test_region_variant_holds_the_error_inside_b_when_started_inside():
    """Inside b, Delta xi = 0 and only k_s sat(Delta x) corrects: it keeps |dx_i| < b."""
    cfg = ControllerConfig(kp_initial=10.0)
    held = _run(cfg, 0.02, laps=2, radius=0.02)
    no_sat = _run(cfg.replace(ks=0.0), 0.02, laps=2, radius=0.02)
    _print('region inside', held)
    _print('region inside, ks = 0', no_sat)
    assert max(held['max']) < B
    assert max(no_sat['max']) > B                    # without eq19's term it reaches b
