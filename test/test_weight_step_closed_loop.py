"""
The weight steps closed loop on the in-process MuJoCo UR5e at the paper's gains.

The paper's Section 4 gains (config/region.yaml, config/tracking.yaml:
alpha = beta = 1, eta = 0.01 per control step), pre-trained near home, one
lap of the lemniscate (after the benchmark's home -> initial position ->
approach moves) and of the circle elsewhere in the workspace.  With the
bounded step (update_laws.bounded_step) every run stays bounded: no ERROR
(no non-finite weights, no guard), finite weights whose norms never exceed
their start + 1, commands within max_joint_velocity, |dx| below 0.5 m.
Bounded is not good: at beta = 1 the e-modification's rest point
W* = G / (beta |e|) is far smaller than the Jacobian needs, so the tracking
layers shrink and the error grows (docs/gains.md); that is the law, not the
step.  The explicit Euler step at the same gains, guard off, ends region
control on the lemniscate with non-finite weights (the test that this one
can fail).
"""

import numpy as np
import pytest

from dlc_ros.bench import tracking
from dlc_ros.bench.pretrained import pretrained_weights
from dlc_ros.core.config import ControllerConfig, PARAMETER_SPECS
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.resources import config_file, read_params
from sim_bridge.sim_core import ArmSim

pytestmark = pytest.mark.slow


def paper_config(variant, **changes):
    """Return the paper's settings of ``variant`` (config/<variant>.yaml) with changes."""
    names = {s.name for s in PARAMETER_SPECS}
    values = {k: v for k, v in read_params(config_file(f'{variant}.yaml')).items()
              if k in names}
    return ControllerConfig.from_dict(values).replace(**changes)


def closed_loop(config, kind, laps=1):
    """Run one deep controller; return max |dx| m, statuses, max norm growth, max |qdot|."""
    dt = 1.0 / tracking.RATE
    sim = ArmSim(control_period=dt)
    plan, _ = tracking.make_plan(kind, sim.true_point_position, laps)
    config = config.replace(kp_ramp_start_time=plan.shape_start)
    ctrl = DeepJacobianController(config)
    ctrl.load(pretrained_weights(ControllerConfig.tracking(), log=lambda *_: None))
    start = np.array(ctrl.network.weight_norms())
    ctrl.reset(sim.tool0_position)
    cmd = np.zeros(6)
    worst_dx, growth, fastest, statuses, reason = 0.0, -np.inf, 0.0, set(), ''
    for i in range(len(plan.times)):
        res = ctrl.step(sim.measured_q[:3], sim.qdot[:3], sim.tool0_position,
                        plan.positions[i], plan.velocities[i], dt, plan.times[i])
        statuses.add(str(res.status))
        if not res.ok:
            reason = res.reason
            break
        worst_dx = max(worst_dx, float(np.linalg.norm(sim.true_point_position
                                                      - plan.positions[i])))
        norms = np.array(ctrl.network.weight_norms())
        assert np.all(np.isfinite(norms))
        growth = max(growth, float(np.max(norms - start)))
        fastest = max(fastest, float(np.max(np.abs(res.qdot))))
        cmd[:3] = res.qdot
        sim.set_velocity_command(cmd)
        sim.step()
    return dict(dx=worst_dx, statuses=statuses, growth=growth, qdot=fastest,
                limit=config.max_joint_velocity, reason=reason)


@pytest.mark.parametrize('kind', ['lemniscate', 'circle'])
@pytest.mark.parametrize('variant', ['region', 'tracking'])
def test_paper_gains_stay_bounded_with_the_bounded_step(variant, kind):
    guard = {'command_norm_limit': 1e9} if variant == 'region' else {}
    r = closed_loop(paper_config(variant, weight_step='bounded', **guard), kind)
    print(f'{variant} {kind}: max |dx| {r["dx"] * 1e3:.1f} mm, norm growth {r["growth"]:.3g}, '
          f'max |qdot| {r["qdot"]:.3f} rad/s, {sorted(r["statuses"])} {r["reason"]}')
    assert not r['reason']
    assert r['growth'] < 1.0
    assert r['qdot'] <= r['limit'] * (1 + 1e-9)
    assert r['dx'] < 0.5


def test_euler_step_at_the_paper_region_gains_ends_with_non_finite_weights():
    r = closed_loop(paper_config('region', weight_step='euler', command_norm_limit=1e9),
                    'lemniscate')
    print(f'euler region lemniscate: max |dx| {r["dx"] * 1e3:.1f} mm, {r["reason"]}')
    assert 'non-finite' in r['reason'] or 'weight_norm_limit' in r['reason']


def test_high_gains_hold_under_camera_sensing_only_with_the_gain_limit():
    """
    eqB4 closed loop: the high-gain profile under 60 Hz poses 30 ms late.

    In-process (bench.tracking.run_one, ``camera`` condition, seeds 0-2, 1
    lap of the lemniscate), alpha 4096 of config/experiment_high_gain.yaml:
    with learning_gain_limit (0.16, in the same file) every lap stays within
    a few mm; with it off (the paper's alpha), the same alpha diverges
    (docs/gains.md section 0).  The free loop is unstable, so *when* it
    blows up depends on round-off: replaying the numpy run's inputs through
    the numba kernel, the commands agree to 1e-16 at first and the
    difference grows about tenfold every 25 pose steps (17 Dec); one
    kernel build's summation order once kept seed 0 at 5.5 mm for the lap.
    Hence three seeds, and most (not all) of them must be lost.

    Both runs set ``learning_step_exponent`` 0: the experiment's tracking file
    (under the high-gain file) now sets eqB6's p = 2, which holds the free loop
    by itself (camera steps learn (T_s/dt)^2 less; CI 17 Dec 14:20: 1.76-1.89 mm,
    none lost, with the gain limit off), so a third run checks that too.
    """
    # at the paper's k_s: the experiment's larger robust term (docs/gains.md 0c) is not
    # what this test is about
    high = dict(read_params(config_file('experiment_high_gain.yaml')), ks=0.001,
                learning_step_exponent=0.0)
    lost = []
    for seed in (0, 1, 2):
        def run(**overrides):
            return tracking.run_one('deep_tracking', 'lemniscate', laps=1, condition='camera',
                                    seed=seed, log=lambda *_: None,
                                    deep_overrides={**high, **overrides})
        limited = run()
        free = run(learning_gain_limit=0.0)
        step_scaled = run(learning_gain_limit=0.0, learning_step_exponent=2.0)
        print(f'seed {seed}: camera lemniscate lap 1: limited {limited["lap_rms_mm"]} mm, '
              f'free {free["lap_rms_mm"]} mm diverged {free["diverged"]}, free with eqB6 '
              f'p = 2 {step_scaled["lap_rms_mm"]} mm')
        assert not limited['diverged'] and not limited['error_steps']
        assert limited['lap_rms_mm'][0] < 5.0
        assert not step_scaled['diverged'] and not step_scaled['error_steps']
        assert step_scaled['lap_rms_mm'][0] < 5.0
        lost.append(free['diverged'] or free['lap_rms_mm'][0] > 50.0)
    assert sum(lost) >= 2, lost
