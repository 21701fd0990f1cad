"""Sensor and tool model of the simulator: rate, latency, tool tip, joint noise, ranges."""

import mujoco
import numpy as np
import pytest

from sim_bridge.sensor_model import check_settings, DEFAULTS, SensorModel
from sim_bridge.sim_core import ArmSim

CMD = [0.4, -0.3, 0.5, 0.3, -0.4, 0.5]


def _run(sim, steps):
    """Step ``sim`` with CMD; return [(step, true tip, released samples)] per step."""
    sim.set_velocity_command(CMD)
    out = [(sim.step_count, sim.true_point_position, sim.pose_samples)]
    for _ in range(steps):
        sim.step()
        out.append((sim.step_count, sim.true_point_position, sim.pose_samples))
    return out


def test_defaults_are_one_exact_pose_per_period_stamped_now():
    """Default: every period releases the exact tip (= tool0) stamped with that period."""
    sim = ArmSim()
    for step, tip, samples in _run(sim, 20):
        assert [s.stamp_step for s in samples] == [step]
        np.testing.assert_array_equal(samples[0].position, tip)
    np.testing.assert_array_equal(sim.true_point_position, sim.true_tool0_position)
    np.testing.assert_array_equal(sim.measured_q, sim.q)


def test_rate_and_latency_stamp_the_measurement_time():
    """60 Hz, 30 ms: 120 poses in 2 s, each the tip at its stamp, released 15 periods later."""
    sim = ArmSim(pose_rate=60.0, pose_latency=0.030)
    trace = _run(sim, 1000)
    tips = {step: tip for step, tip, _ in trace}
    released = [(step, s) for step, _, samples in trace for s in samples]
    stamps = [s.stamp_step for _, s in released]
    # stamps: the first period at or after each k / 60 s (periods of 2 ms)
    expected = [int(np.ceil(k * 500.0 / 60.0 - 1e-9)) for k in range(121)]
    assert stamps == [e for e in expected if e + 15 <= 1000]
    for step, s in released:
        assert step - s.stamp_step == 15
        np.testing.assert_array_equal(s.position, tips[s.stamp_step])
    # the latest released pose stays available between samples
    np.testing.assert_array_equal(sim.tool0_position, released[-1][1].position)


def test_fault_delay_keeps_fresh_stamps_on_top_of_latency():
    """pose_delay_steps: old data, stamp as if fresh (invisible); latency still shows."""
    sim = ArmSim(pose_delay_steps=4, pose_latency=0.004)
    trace = _run(sim, 30)
    tips = {step: tip for step, tip, _ in trace}
    for step, _, samples in trace[6:]:
        (s,) = samples
        assert s.stamp_step == step - 2  # only the 2-period latency is visible
        np.testing.assert_array_equal(s.position, tips[step - 6])


def test_pose_noise_is_seeded_with_the_set_std():
    """Noise: the set std, the same per seed, other per seed, independent of joint noise."""
    def errors(seed, joint_noise=0.0):
        sim = ArmSim(pose_noise_std=2e-4, pose_rate=60.0, seed=seed,
                     joint_noise_std=joint_noise)
        out = []
        for step, tip, samples in _run(sim, 3000):
            out += [s.position - tip for s in samples]
        return np.array(out)

    a, b, c = errors(3), errors(3), errors(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    np.testing.assert_array_equal(a, errors(3, joint_noise=1e-3))
    assert np.std(a) == pytest.approx(2e-4, rel=0.2)


def test_joint_noise_on_positions_only():
    """joint_noise_std perturbs the published positions (set std), not the true state."""
    sim = ArmSim(joint_noise_std=1e-3, seed=1)
    diffs = []
    for _ in range(500):
        sim.step()
        diffs.append(sim.measured_q - sim.q)
    assert np.std(diffs) == pytest.approx(1e-3, rel=0.15)
    np.testing.assert_array_equal(ArmSim(joint_noise_std=1e-3, seed=1).measured_q,
                                  ArmSim(joint_noise_std=1e-3, seed=1).measured_q)


def test_tool_tip_pose_and_jacobian():
    """The tip is tool0 + R offset; the Jacobian is that of the tip (finite differences)."""
    offset = np.array([0.02, -0.05, 0.15])
    sim = ArmSim(tool_offset=offset)
    _run(sim, 50)
    rot = sim.data.site_xmat[sim._site].reshape(3, 3)
    np.testing.assert_allclose(sim.true_point_position,
                               sim.true_tool0_position + rot @ offset, atol=1e-12)
    jac, q0, h = sim.jacobian(), sim.q, 1e-6
    fd = np.zeros((3, 6))
    for j in range(6):
        for sign in (1.0, -1.0):
            q = q0.copy()
            q[j] += sign * h
            sim.data.qpos[:] = q
            mujoco.mj_kinematics(sim.model, sim.data)
            fd[:, j] += sign * sim.true_point_position / (2 * h)
    np.testing.assert_allclose(jac, fd, atol=1e-6)


def test_tool_offset_changed_at_run_time():
    """Grasping a tool moves the next sample's point at once; queued samples keep tool0."""
    sim = ArmSim(pose_latency=0.01)
    _run(sim, 10)
    before = sim.true_point_position
    sim.set_sensor(tool_offset=[0.0, 0.0, 0.15])
    assert np.linalg.norm(sim.true_point_position - before) == pytest.approx(0.15)
    sim.step()
    (s,) = sim.pose_samples
    assert np.linalg.norm(s.position - sim.true_tool0_position) < 0.02  # measured pre-grasp
    for _ in range(5):
        sim.step()
    (s,) = sim.pose_samples
    assert np.linalg.norm(s.position - sim.true_tool0_position) > 0.14


@pytest.mark.parametrize('change, words', [
    (dict(pose_rate=600.0), 'joint-state rate'),
    (dict(pose_latency=-0.01), 'pose_latency'),
    (dict(pose_noise_std=float('nan')), 'pose_noise_std'),
    (dict(joint_noise_std=-1.0), 'joint_noise_std'),
    (dict(pose_delay_steps=1.5), 'pose_delay_steps'),
    (dict(tool_offset=[0.0, 0.1]), 'tool_offset'),
    (dict(tool_offset=[0.0, 0.0, 2.0]), 'tool_offset'),
])
def test_bad_settings_refused_with_reason(change, words):
    """Each bad setting names itself; a refused change leaves the model as it was."""
    assert words in check_settings(dict(DEFAULTS, **change), 0.002)
    model = SensorModel(0.002, pose_rate=60.0)
    with pytest.raises(ValueError, match=words):
        model.configure(**change)
    assert model.settings == dict(DEFAULTS, pose_rate=60.0)
    with pytest.raises(ValueError, match=words):
        ArmSim(**change)


def test_node_publishes_slow_late_poses_and_takes_a_tool_at_run_time(ros):
    """Over ROS: 100 Hz poses stamped 10 ms before release; tool_offset as a parameter."""
    from rclpy.parameter import Parameter
    from sim_support import LockstepDriver, lockstep_node, PERIOD_NS, stamp_ns

    driver = LockstepDriver(ros)
    node = lockstep_node(ros, pose_rate=100.0, pose_latency=0.01)
    driver.run([[0.2] * 6] * 40)
    stamps = sorted({stamp_ns(p) // PERIOD_NS for p in driver.poses.all()})
    assert stamps == list(range(0, 36, 5))
    refused = node.set_parameters([Parameter('pose_rate', value=1000.0)])[0]
    assert not refused.successful and 'joint-state rate' in refused.reason
    bad = node.set_parameters([Parameter('tool_offset', value=[0.0, 0.1])])[0]
    assert not bad.successful and 'tool_offset' in bad.reason
    ok = node.set_parameters([Parameter('tool_offset', value=[0.0, 0.0, 0.15])])[0]
    assert ok.successful
    np.testing.assert_allclose(node.sim.sensor.tool_offset, [0.0, 0.0, 0.15])
    assert np.linalg.norm(node.sim.true_point_position - node.sim.true_tool0_position) \
        == pytest.approx(0.15)
