"""The sim node in lockstep: determinism, Jacobian vs published pose, parameters."""

import numpy as np
from rclpy.parameter import Parameter
from sim_support import LockstepDriver, lockstep_node, stamp_ns

COMMANDS = [[0.2 * np.sin(0.1 * k + j) for j in range(6)] for k in range(60)]


def _run_once(ros, name):
    driver = LockstepDriver(ros, name)
    node = lockstep_node(ros)
    states = driver.run(COMMANDS)
    ros.executor.remove_node(node)
    node.destroy_node()
    return [(stamp_ns(s), tuple(s.position), tuple(s.velocity), tuple(s.effort))
            for s in states]


def test_lockstep_is_deterministic(ros):
    """Two runs with the same commands give bit-identical states, one period per command."""
    first = _run_once(ros, 'driver_a')
    second = _run_once(ros, 'driver_b')
    assert first == second
    assert [s[0] for s in first] == [k * 2_000_000 for k in range(len(COMMANDS) + 1)]


def test_published_jacobian_matches_pose_differences(ros):
    """x(k+1) - x(k) equals J(k) (q(k+1) - q(k)) to second order along a lockstep run."""
    driver = LockstepDriver(ros)
    lockstep_node(ros)
    cmd = [0.3, -0.3, 0.4, 0.5, -0.5, 0.5]
    states = driver.run([cmd] * 15)
    poses = {stamp_ns(p): p.pose.position for p in driver.poses.all()}
    jacs = {}
    for s, j in zip(driver.states.all(), driver.jacobians.all()):
        jacs.setdefault(stamp_ns(s), np.array(j.data).reshape(3, 6))
    checked = 0
    for a, b in zip(states[5:], states[6:]):
        ta, tb = stamp_ns(a), stamp_ns(b)
        if ta not in poses or tb not in poses or ta not in jacs or tb not in jacs:
            continue
        dx = np.array([poses[tb].x - poses[ta].x, poses[tb].y - poses[ta].y,
                       poses[tb].z - poses[ta].z])
        dq = np.array(b.position) - np.array(a.position)
        predicted = 0.5 * (jacs[ta] + jacs[tb]) @ dq  # trapezoid: second-order accurate
        assert np.linalg.norm(dx) > 1e-4
        np.testing.assert_allclose(predicted, dx, atol=1e-3 * np.linalg.norm(dx))
        checked += 1
    assert checked >= 5


def test_invalid_parameters_refused_with_reason(ros):
    """Out-of-range, wrong-length and read-only parameter changes are refused."""
    node = lockstep_node(ros)
    bad = [Parameter('pose_noise_std', value=-1.0),
           Parameter('initial_positions', value=[0.0] * 5),
           Parameter('initial_positions', value=[0.0, 0.0, 4.0, 0.0, 0.0, 0.0]),
           Parameter('mode', value='realtime'),
           Parameter('pose_drop_probability', value=1.5)]
    for param in bad:
        result = node.set_parameters([param])[0]
        assert not result.successful and result.reason, param.name
    assert node.get_parameter('mode').value == 'lockstep'
    ok = node.set_parameters([Parameter('pose_delay_steps', value=2)])[0]
    assert ok.successful and node.sim.pose_delay_steps == 2
