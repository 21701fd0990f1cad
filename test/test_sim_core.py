"""The MuJoCo core: Jacobian, velocity servos, limits, pose corruption (sim_bridge.sim_core)."""

import numpy as np
import pytest

from sim_bridge.sim_core import ArmSim
from dlc_ros.robots.ur5e import HOME_Q, position_jacobian, tool0_position


def test_jacobian_matches_finite_differences():
    """mj_jacSite equals central differences of the tool0 position (and the DH Jacobian)."""
    sim = ArmSim()
    rng = np.random.default_rng(7)
    h = 1e-6
    for q in rng.uniform(-2.5, 2.5, size=(20, 6)):
        sim.reset(q)
        jac = sim.jacobian()
        fd = np.empty((3, 6))
        for j in range(6):
            dq = np.zeros(6)
            dq[j] = h
            sim.reset(q + dq)
            xp = sim.true_tool0_position
            sim.reset(q - dq)
            fd[:, j] = (xp - sim.true_tool0_position) / (2 * h)
        np.testing.assert_allclose(jac, fd, atol=1e-7)
        np.testing.assert_allclose(jac, position_jacobian(q), atol=1e-9)


def test_state_after_reset_and_step():
    """Pose and Jacobian are those of the current q after stepping (not one substep old)."""
    sim = ArmSim()
    np.testing.assert_allclose(sim.q, HOME_Q)
    sim.set_velocity_command([0.5, -0.4, 0.3, 0.2, -0.2, 0.1])
    sim.step_for(0.1)
    assert sim.step_count == 50 and sim.time == pytest.approx(0.1)
    np.testing.assert_allclose(sim.tool0_position, tool0_position(sim.q), atol=1e-9)
    np.testing.assert_allclose(sim.jacobian(), position_jacobian(sim.q), atol=1e-9)
    quat = sim.tool0_quaternion
    assert quat.shape == (4,) and np.linalg.norm(quat) == pytest.approx(1.0)


def test_constant_velocity_is_tracked_within_servo_lag():
    """After a few 2 ms periods every joint moves at the commanded velocity."""
    cmd = np.array([0.3, -0.25, 0.4, 0.5, -0.5, 0.6])
    sim = ArmSim()
    sim.set_velocity_command(cmd)
    sim.step_for(0.02)  # 10 periods: past the lag of a small step
    np.testing.assert_allclose(sim.qdot, cmd, rtol=0.02)
    q0 = sim.q
    sim.step_for(0.5)
    np.testing.assert_allclose((sim.q - q0) / 0.5, cmd, rtol=0.01)


def test_random_configurations_track_moderate_commands():
    """Servos are stable everywhere: |command| <= 1 rad/s tracked to 2 % after 50 ms."""
    rng = np.random.default_rng(11)
    for _ in range(25):
        q = rng.uniform(-2.5, 2.5, 6)
        cmd = rng.uniform(-1.0, 1.0, 6)
        sim = ArmSim(initial_positions=q)
        sim.set_velocity_command(cmd)
        sim.step_for(0.05)
        np.testing.assert_allclose(sim.qdot, cmd, atol=0.02)


def test_small_step_reaches_63_percent_within_two_periods():
    """The documented lag: 63 % of a 0.2 rad/s step within 2 periods on every joint."""
    for j in range(6):
        sim = ArmSim()
        cmd = np.zeros(6)
        cmd[j] = 0.2
        sim.set_velocity_command(cmd)
        sim.step_for(0.004)
        assert sim.qdot[j] >= 0.632 * 0.2, f'joint {j}: {sim.qdot[j]:.4f} rad/s'


@pytest.mark.parametrize('joint', range(6))
def test_command_clamped_to_pi_and_torque_limited(joint):
    """A 10 rad/s command is clamped to pi rad/s; drive torques stay within 150/28 N m."""
    sim = ArmSim()
    cmd = np.zeros(6)
    cmd[joint] = -10.0 if joint % 2 else 10.0
    applied = sim.set_velocity_command(cmd)
    assert applied[joint] == pytest.approx(np.copysign(np.pi, cmd[joint]))
    limits = np.array([150, 150, 150, 28, 28, 28]) + 1e-9
    peak = np.zeros(6)
    for _ in range(100):
        sim.step()
        assert abs(sim.qdot[joint]) <= np.pi * 1.001
        peak = np.maximum(peak, np.abs(sim.effort))
        assert np.all(np.abs(sim.effort) <= limits)
    assert abs(sim.qdot[joint]) == pytest.approx(np.pi, rel=0.01)
    if joint < 3:  # the big joints accelerate at their torque limit
        assert peak[joint] == pytest.approx(150.0)


@pytest.mark.parametrize('bad', [[0.1] * 5, [0.1] * 7, [0.1, np.nan, 0, 0, 0, 0],
                                 [np.inf, 0, 0, 0, 0, 0]])
def test_bad_command_refused_previous_held(bad):
    """Wrong length or non-finite commands raise and keep the previous command."""
    sim = ArmSim()
    sim.set_velocity_command([0.1, 0.2, 0.3, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        sim.set_velocity_command(bad)
    np.testing.assert_allclose(sim.command, [0.1, 0.2, 0.3, 0.0, 0.0, 0.0])


def test_pose_delay_and_noise_are_seeded():
    """Delay shows the pose of N periods ago; noise has the set std and repeats per seed."""
    cmd = [0.5, 0.5, 0.5, 0.0, 0.0, 0.0]
    exact, delayed = ArmSim(), ArmSim(pose_delay_steps=3)
    trace = []
    for sim in (exact, delayed):
        sim.set_velocity_command(cmd)
    for _ in range(10):
        exact.step()
        delayed.step()
        trace.append(exact.tool0_position)
    np.testing.assert_allclose(delayed.tool0_position, trace[-4], atol=1e-12)
    np.testing.assert_allclose(delayed.true_tool0_position, trace[-1], atol=1e-12)

    def noisy(seed):
        sim = ArmSim(pose_noise_std=0.001, seed=seed)
        errs = []
        for _ in range(400):
            sim.step()
            errs.append(sim.tool0_position - sim.true_tool0_position)
        return np.array(errs)

    a, b, c = noisy(1), noisy(1), noisy(2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.std(a) == pytest.approx(0.001, rel=0.15)


def test_invalid_initial_positions_refused():
    """Wrong length, non-finite or out-of-range initial positions name the problem."""
    for q, word in (([0.0] * 5, '6 values'), ([np.nan] * 6, 'finite'),
                    ([0.0, 0.0, 4.0, 0.0, 0.0, 0.0], 'elbow_joint')):
        with pytest.raises(ValueError, match=word):
            ArmSim(initial_positions=q)
