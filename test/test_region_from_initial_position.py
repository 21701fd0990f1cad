"""
Region control started at the paper's initial position, no approach (issue 12, item 1).

The paper's region experiment as it reads (bench.tracking kind
``lemniscate_from_initial``): the UR5e at rest at x(0) = [-0.407, -0.300,
0.194] m, the first lap of the lemniscate (T = 20 s) starting at t = 0 with
x_d(0) = c + r1 0.24 m away, k_p ramped from k_0 = 0.01; the experiment's
region settings (config/region.yaml + config/experiment_region.yaml) and
the benchmark's pre-trained weights, fitted near home 0.78 m away, so the
network extrapolates at the start (|J_hat - J| / |J| = 1.03 there).

Bounded: |dx| never exceeds |dx(0)| + 5 mm (it falls from 244 mm to the
bound within ~6 s), every weight array's Frobenius norm stays below its
pre-trained value + 1, no ERROR.  Converges: the second lap's RMS is below
1.5 b and its max below 5 b (b = region_bound = 1 mm; measured 0.75 / 2.3 mm).

The same run with either of two earlier settings is lost (|dx| > 0.3 m
within 8 s), so the first test can fail: without the sigma_min floor (eqP1,
jacobian_sigma_floor 0), the region error's learning over the 0.24 m catch-up
drives sigma_min(J_hat) from 0.47 to 4e-5 m/rad; with the region error
clipped at 0.1 m instead of 0.03 (eqR1, the setting before 17 Dec) the same
happens twice as fast.  docs/gains.md "Region control from the paper's
initial position" has the traces.
"""

import numpy as np
import pytest

from dlc_ros.bench import roster, tracking
from dlc_ros.core.config import ControllerConfig
from sim_bridge.sim_core import ArmSim

pytestmark = pytest.mark.slow

KIND = 'lemniscate_from_initial'
ABORT = 0.3


def from_initial_position(laps, **changes):
    """Run deep_region from the initial position; return the run's figures."""
    dt = 1.0 / tracking.RATE
    sim = ArmSim(tracking.start_joints(KIND, tracking.robots.get()), control_period=dt)
    idx = sim.robot.controlled_indices()
    plan, period = tracking.make_plan(KIND, sim.true_point_position, laps)
    assert plan.shape_start == 0.0           # no move, no approach
    ctrl = roster.build('deep_region', lambda: sim.jacobian()[:, idx], sim.q,
                        log=lambda *_: None, deep_overrides=changes)
    start = np.array(ctrl.network.weight_norms())
    ctrl.reset(sim.tool0_position)
    cmd = np.zeros(sim.num_joints)
    err, norms, reason = [], [], ''
    for i in range(len(plan.times)):
        res = ctrl.step(sim.measured_q[idx], sim.qdot[idx], sim.tool0_position,
                        plan.positions[i], plan.velocities[i], dt, plan.times[i])
        err.append(np.linalg.norm(sim.true_point_position - plan.positions[i]))
        if not res.ok:
            reason = res.reason
            break
        norms.append(ctrl.network.weight_norms())
        cmd[idx] = res.qdot
        sim.set_velocity_command(cmd)
        sim.step()
        if not err[-1] < ABORT:
            break
    err = np.array(err)
    last = err[int(round((laps - 1) * period * tracking.RATE)):]
    return dict(dx0=err[0], dx_max=err.max(), t_end=plan.times[len(err) - 1],
                lost=bool(reason) or not err[-1] < ABORT, reason=reason,
                growth=float(np.max(np.array(norms) - start)), start_norms=start,
                end_norms=np.array(norms[-1]), last_rms=float(np.sqrt(np.mean(last ** 2))),
                last_max=float(last.max()), complete=len(err) == len(plan.times))


def test_region_control_from_the_initial_position_stays_bounded_and_converges():
    r = from_initial_position(laps=2)
    b = ControllerConfig().region_bound
    print(f'|dx(0)| {r["dx0"] * 1e3:.1f} mm, max {r["dx_max"] * 1e3:.1f} mm; weight norms '
          f'{np.round(r["start_norms"], 2)} -> {np.round(r["end_norms"], 2)} (max growth '
          f'{r["growth"]:.3g}); lap 2 RMS {r["last_rms"] * 1e3:.3f} mm, max '
          f'{r["last_max"] * 1e3:.3f} mm {r["reason"]}')
    assert not r['lost'] and r['complete'], r['reason']
    assert 0.24 < r['dx0'] < 0.25
    assert r['dx_max'] <= r['dx0'] + 0.005
    assert r['growth'] < 1.0
    assert r['last_rms'] < 1.5 * b
    assert r['last_max'] < 5.0 * b


@pytest.mark.parametrize('earlier', [dict(jacobian_sigma_floor=0.0),
                                     dict(region_error_limit=0.1)],
                         ids=['no sigma floor', 'region error clipped at 0.1 m'])
def test_the_same_start_is_lost_with_earlier_settings(earlier):
    r = from_initial_position(laps=1, **earlier)
    print(f'{earlier}: max |dx| {r["dx_max"] * 1e3:.1f} mm at {r["t_end"]:.2f} s {r["reason"]}')
    assert r['lost'] and r['t_end'] < 8.0
