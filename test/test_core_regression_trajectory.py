"""
Regression pin: a 200-step closed loop of DeepJacobianController.

The reference values were computed by the controller before the hot-path
optimisation of the core (commit 7e1c9ac); any later change of the step's
arithmetic beyond float round-off (rtol 1e-9) fails here.  The first three
cases pin the Euler weight step; the *_bounded cases (added with
update_laws.bounded_step; in region_bounded weight_rate_limit is small enough
for the normaliser to act) pin the bounded step.  Each case runs the
teacher problem of core_support (perturbed start, kinematic plant,
lemniscate) and checks q, x, the observers x_hat (2, 3), sums over the
steps of qdot . [1, 2, 3], potentials, cond, estimated errors, weight norms,
damped, velocity_scaled and kp, and two checksums of the final weights.
Both core kernels (core_kernel numpy, the reference, and numba where it
imports) are pinned to the same values.
"""

from core_support import DT, lemniscate, perturbed_weights, Q0, teacher_network
import numpy as np
import pytest

from dlc_ros.core import compiled_step
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController

CASES = {
    'region': ('region', dict(weight_step='euler')),
    'tracking': ('tracking', dict(weight_step='euler')),
    'region_damped_scaled': ('region', dict(damping_sigma_threshold=5.0,
                                            max_joint_velocity=0.05, weight_step='euler')),
    'region_bounded': ('region', dict(weight_step='bounded', weight_rate_limit=1.0)),
    'tracking_bounded': ('tracking', dict(weight_step='bounded', alpha_tracking_output=50.0,
                                          weight_rate_limit=100.0)),
}

REFERENCE = {
    'region': [
        0.3172163939802312, -0.7438020801407943, 0.978112192772544, -0.03886083357091641,
        -0.001384044729028104, -0.010732077802586044, -0.0355529968461108,
        0.0009831026612130778, -0.008753464422678159, -0.03561272174026457,
        0.0010118203596656558, -0.007662346100103639, 31.974406008138498, 19781.0943880522,
        658.0700751019032, -0.5856175266616902, 6754.263023140351, 0.0, 0.0, 1745.255,
        -1.811901453004481, 10.921966446643932,
    ],
    'tracking': [
        0.31302312208597366, -0.7474658141408959, 0.9814957287464622, -0.03831643885274603,
        -0.0005900013091396143, -0.008902803738659522, -0.013622447781795527,
        0.0022382686841790236, -0.006787391795198702, -0.017131322672671773,
        0.0048901182483892585, 0.007454140572032246, 31.289340021785232, 0.07931210325784337,
        625.2242180860294, -3.77419557584057, 6945.231263355532, 0.0, 0.0, 2000.0,
        -1.6315516465412438, 11.694842949262972,
    ],
    'region_damped_scaled': [
        0.28913778580846666, -0.7899857387854481, 1.004216091117391, -0.01377618874055104,
        0.0014954324157538993, 0.0038352100933234704, -0.012764498000596217,
        0.0005068824668809096, 0.0029275657136249834, -0.012618418352320766,
        0.00126152094572399, 0.003122336282520704, 10.90729079487213, 4341376.996998141,
        11925.224846058072, 0.35973411771044517, 5901.14346330231, 200.0, 200.0, 1745.255,
        0.5047148188046524, 13.14583894463383,
    ],
    'region_bounded': [
        0.3171081491196404, -0.7438883574825113, 0.9781446947676427, -0.03885037453503415,
        -0.0013539053990673877, -0.010716172451956869, -0.03552721391366913,
        0.0010323200121308967, -0.008619844555040284, -0.03556042410225099,
        0.0010459105593389568, -0.007601433067067926, 31.88275922877303, 20172.599102618267,
        652.8583358578568, -0.6067504462830294, 6844.14863274986, 0.0, 0.0, 1745.255,
        -1.738450608232838, 11.346841065093837,
    ],
    'tracking_bounded': [
        0.32611342475456895, -0.7360072484425741, 0.9725303453980271, -0.040174665064181075,
        -0.0033266858820317855, -0.013705376984477791, -0.010544872282935967,
        0.0033644320522785314, -0.009412703573749657, -0.01283164480333597,
        0.005071246872219421, 0.007788027791750406, 35.84498203175173, 0.09140719621133825,
        742.3778006000489, -4.63888687053803, 6869.293437555479, 0.0, 0.0, 2000.0,
        -1.3535351839721914, 12.00308632909178,
    ],
}


def _trajectory_summary(variant, steps=200, kernel='numpy', **overrides):
    """Run the closed loop and return the summary vector (22,) described above."""
    overrides['core_kernel'] = kernel
    if variant == 'tracking':
        cfg = ControllerConfig.tracking(kp_ramp_duration=0.1, **overrides)
    else:
        cfg = ControllerConfig(kp_ramp_duration=0.1, **overrides)
    ctrl = DeepJacobianController(cfg)
    teacher = teacher_network()
    ctrl.network.set_weights(perturbed_weights(teacher, 0.2))
    q, qdot, x = Q0.copy(), np.zeros(3), np.array([0.004, -0.003, 0.002])
    ctrl.reset(np.zeros(3))
    acc = np.zeros(8)
    for i in range(steps):
        t = i * DT
        x_d, xdot_d = lemniscate(t, 2.0)
        r = ctrl.step(q, qdot, x, x_d, xdot_d, DT, t)
        assert r.ok, r.reason
        acc += [r.qdot @ [1, 2, 3], r.potentials.sum(), r.cond, r.estimated_errors.sum(),
                r.weight_norms.sum(), float(r.damped), float(r.velocity_scaled), r.kp]
        qdot = r.qdot
        x = x + DT * (teacher.jacobian(q) @ qdot)
        q = q + DT * qdot
    w = np.concatenate([a.ravel() for a in ctrl.network.arrays()])
    return np.concatenate([q, x, ctrl.x_hat.ravel(), acc,
                           [w @ np.arange(w.size) / w.size, w.sum()]])


@pytest.mark.parametrize('kernel', ['numpy', 'numba'])
@pytest.mark.parametrize('case', sorted(CASES))
def test_closed_loop_matches_reference(case, kernel):
    if kernel == 'numba' and compiled_step.numba_problem():
        pytest.skip(compiled_step.numba_problem())
    variant, overrides = CASES[case]
    got = _trajectory_summary(variant, kernel=kernel, **overrides)
    np.testing.assert_allclose(got, REFERENCE[case], rtol=1e-9, atol=1e-15)
