"""Slow, late poses matched with the joint state of their stamp (core and node)."""

from controller_support import FakeRobot, make_controller
from harness import wait_for
import numpy as np
import pytest

from dlc_ros.core.pose_matching import PoseMatcher
from dlc_ros.robots.ur5e import tool0_position


def test_match_interpolates_at_the_stamp_and_uses_the_mean_velocity():
    """Match: q(t_m) interpolated between joint states, qdot = dq / dt between matches."""
    m = PoseMatcher()
    q = lambda t: np.array([t, 2.0 * t, -t])  # noqa: E731 - a straight line in joint space
    for k in range(10):
        assert m.add_joint_state(0.01 * k, q(0.01 * k), np.full(3, 9.0)) is None
    assert m.add_pose(0.025, [1.0, 2.0, 3.0])
    first = m.match()
    np.testing.assert_allclose(first.q, q(0.025))
    np.testing.assert_allclose(first.qdot, 9.0)  # the first match: interpolated qdot
    assert first.dt is None and first.t == 0.025
    m.add_pose(0.055, [1.0, 2.0, 3.0])
    second = m.match()
    assert second.dt == pytest.approx(0.03)
    np.testing.assert_allclose(second.qdot, [1.0, 2.0, -1.0])  # mean over the interval
    np.testing.assert_array_equal(second.x, [1.0, 2.0, 3.0])


def test_waits_for_the_joint_state_and_drops_stale_or_superseded_poses():
    """A pose newer than the joint states waits; old, repeated, superseded: not stepped."""
    m = PoseMatcher(horizon=0.05, max_gap=0.02)
    for k in range(40):
        m.add_joint_state(0.002 * k, np.zeros(3), np.zeros(3))
    assert m.add_pose(0.1, np.zeros(3)) and m.match() is None  # in the future: waits
    assert m.add_joint_state(0.1, np.ones(3), np.zeros(3)).t == 0.1
    assert not m.add_pose(0.1, np.zeros(3))  # repeated stamp
    m.add_pose(0.102, np.zeros(3))
    m.add_pose(0.104, np.zeros(3))  # supersedes 0.102 before a joint state came
    assert m.dropped == 1
    assert m.add_joint_state(0.104, np.ones(3), np.zeros(3)).dt == pytest.approx(0.004)
    m.add_pose(0.2, np.zeros(3))
    m2 = m.add_joint_state(0.2, np.ones(3), np.zeros(3))
    assert m2.dt is None  # longer than max_gap: a new chain
    late = PoseMatcher(horizon=0.05)
    for k in range(60):
        late.add_joint_state(0.002 * k, np.zeros(3), np.zeros(3))
    late.add_pose(0.01, np.zeros(3))  # older than the kept joint states
    assert late.match() is None and late.dropped == 1


@pytest.mark.ros
def test_node_steps_once_per_pose_on_its_stamp_and_holds_between(ros):
    """pose_matching: every state answered once; the core sees x, q, x_d of the pose stamp."""
    node = make_controller(ros, pose_matching=True, pose_max_age=0.1)
    robot = FakeRobot(ros)
    robot.wait_connected()
    goal = tool0_position(robot.q) + [0.0, 0.0, 0.002]
    robot.send_trajectory([0.0], [goal])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    calls, real_step = [], node.core.step

    def spy(q, qdot, x, x_d, xdot_d, dt, t):
        calls.append((np.array(q), np.array(qdot), np.array(x), np.array(x_d), dt))
        return real_step(q, qdot, x, x_d, xdot_d, dt, t)

    node.core.step = spy
    history, commands = {}, []
    cmd = np.zeros(6)
    for k in range(1, 61):
        robot.q = robot.q + cmd * 0.002
        robot.t += 0.002
        history[k] = (robot.t, robot.q.copy())
        n = len(robot.commands)
        robot.js_pub.publish(robot.joint_state(robot.t, robot.q, cmd))
        wait_for(lambda: len(robot.commands) > n, 10.0, f'the answer to state {k}')
        cmd = np.array(robot.commands.last().data)
        commands.append(cmd)
        if k % 5 == 0 and k > 5:  # 100 Hz poses, 10 ms (5 periods) late
            t_m, q_m = history[k - 5]
            robot.pose_pub.publish(robot.pose(t_m, tool0_position(q_m)))
            wait_for(lambda: node.matcher.latest_pose_time == pytest.approx(t_m), 10.0,
                     'the pose reaching the controller')
    assert len(robot.commands) == len(commands) + 1  # + the answer of wait_connected
    stepped = [k for k in range(11, 61, 5)]
    assert len(calls) == len(stepped)
    for i, (k, (q, qdot, x, x_d, dt)) in enumerate(zip(stepped, calls)):
        t_m, q_m = history[k - 6]
        np.testing.assert_allclose(q, q_m[:3], atol=1e-12)
        np.testing.assert_allclose(x, tool0_position(q_m), atol=1e-12)
        np.testing.assert_allclose(x_d, goal, atol=1e-9)
        if i:
            prev = history[k - 11][1]
            assert dt == pytest.approx(0.01)
            np.testing.assert_allclose(qdot, (q_m[:3] - prev[:3]) / 0.01, atol=1e-9)
    # between poses the command is held, not recomputed
    for k in range(12, 61):
        if k not in stepped:
            np.testing.assert_array_equal(commands[k - 1], commands[k - 2])
    assert np.any(commands[-1] != 0.0)


def test_experiment_condition_args():
    """Experiment --condition: sim sensor args, controller matching, metadata, tool event."""
    from dlc_ros.tools.experiment import build_parser
    from dlc_ros.tools.experiment_condition import condition_args

    meta, ctrl, sim, events = condition_args('camera+tool', lap_start=17.0, lap_period=20.0)
    assert sim == ['-p', 'pose_noise_std:=0.0002', '-p', 'pose_rate:=60.0',
                   '-p', 'pose_latency:=0.03']
    assert ctrl == ['-p', 'pose_matching:=true', '-p', 'pose_max_age:=0.1',
                    '-p', 'pose_noise_std:=0.0002']
    assert meta['condition'] == 'camera+tool' and '60 Hz' in meta['condition_description']
    assert events == [(37.0, {'tool_offset': [0.0, 0.0, 0.15]})]
    assert condition_args('ideal', 17.0, 20.0)[1:] == ([], [], [])
    assert build_parser().parse_args(['--condition', 'camera']).condition == 'camera'
    with pytest.raises(SystemExit):
        build_parser().parse_args(['--condition', 'fog'])
