"""
Faulty desired trajectories while one runs (docs/faults.md, rows T1-T10).

Invalid messages are rejected with a reason and the current motion is kept;
so are trajectories the arm cannot follow (beyond its reach, too fast) and
start stamps far from the controller's clock; with the reach check off an
unreachable target is chased at the velocity limit without any unsafe
command.
"""

import math

from harness import wait_for
import numpy as np
import pytest
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.robots.ur5e import HOME_Q, tool0_position
from dlc_ros.ros import conversions as cv

pytestmark = pytest.mark.ros
pytest_plugins = ('faults_support',)  # fixtures make_loop, home_weights

X0 = tool0_position(HOME_Q)


def _points(k=3):
    return np.linspace(0.0, 1.0, k), X0 + np.linspace(0.0, 0.01, k)[:, None] * [0, 0, 1]


def _empty(loop):
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = 'base'
    msg.joint_names = ['tool0']
    loop.traj_pub.publish(msg)


def _non_monotonic(loop):
    t, p = _points()
    loop.send_trajectory([0.0, 0.6, 0.3], p)


def _wrong_frame(loop):
    loop.send_trajectory(*_points(), frame_id='world')


def _nan_position(loop):
    t, p = _points()
    p[1, 0] = math.nan
    loop.send_trajectory(t, p)


def _inf_velocity(loop):
    t, p = _points()
    v = np.zeros_like(p)
    v[2, 2] = math.inf
    loop.send_trajectory(t, p, v)


INVALID = {
    'empty': (_empty, 'no points'),
    'non_monotonic': (_non_monotonic, 'increase strictly'),
    'wrong_frame': (_wrong_frame, "'world'"),
    'nan_position': (_nan_position, 'not finite'),
    'inf_velocity': (_inf_velocity, 'velocity is not finite'),
}


def test_invalid_trajectories_are_rejected_and_motion_kept(make_loop):
    loop = make_loop()
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=1.5)
    loop.tracking()
    ctrl, board = loop.ctrl, loop.ctrl.board
    generation = ctrl.tracker.generation
    for i, (kind, (publish, text)) in enumerate(sorted(INVALID.items())):
        steps = board.counter('steps')
        publish(loop)
        wait_for(lambda: board.counter('rejected_trajectories') == i + 1, 10.0,
                 f'{kind} rejected')
        assert text in board._values['last_rejected_trajectory'], kind
        loop.wait_diag('dlc_controller', 'WARN', text)
        wait_for(lambda: board.counter('steps') > steps + 2, 30.0, f'stepping after {kind}')
    assert ctrl.tracker.generation == generation  # the move was never replaced
    assert board.counter('accepted_trajectories') == 1
    wait_for(lambda: loop.sim_time() > 2.0, 60.0, 'the move to end')
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3  # the move still ended on target
    loop.assert_commands_safe()


def test_unreachable_target_is_refused_and_motion_kept(make_loop):
    """T6: a set-point 1.5 m away is beyond the arm's reach: refused, the move goes on."""
    loop = make_loop()
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=1.5)
    loop.tracking()
    board = loop.ctrl.board
    loop.send_trajectory([0.5], [X0 + [1.5, 0.0, 0.0]])
    wait_for(lambda: board.counter('rejected_trajectories') == 1, 30.0, 'far target refused')
    reason = board._values['last_rejected_trajectory']
    assert "beyond the arm's reach of 0.988 m" in reason, reason
    loop.wait_diag('dlc_controller', 'WARN', 'reach')
    assert board.counter('accepted_trajectories') == 1
    wait_for(lambda: loop.sim_time() > 2.0, 60.0, 'the move to end')
    err = loop.errors.last().vector
    assert np.linalg.norm([err.x, err.y, err.z]) < 1e-3
    loop.assert_commands_safe()


def test_unreachable_target_with_reach_check_off_is_chased_safely(make_loop):
    """T6b: with check_reach off the 1.5 m point is chased at the velocity limit, never beyond."""
    loop = make_loop(controller=dict(check_reach=False))
    loop.send_move(duration=0.5)
    loop.tracking()
    board = loop.ctrl.board
    loop.send_trajectory([0.0], [X0 + [1.5, 0.0, 0.0]])
    wait_for(lambda: board.counter('accepted_trajectories') == 2, 30.0, 'far target')
    n = len(loop.diag)
    loop.run_for(1.0)
    status, reason = board.status
    print('after 1 s:', status, reason)
    # chased at the limit (WARN), into the stretched-arm singularity (WARN, damped), or
    # stopped by the command-norm guard (ERROR, latched)
    assert (status == 'WARN' and ('velocity limit' in reason or 'singularity' in reason)) or \
        (status == 'ERROR' and 'command_norm_limit' in reason), (status, reason)
    assert n < len(loop.diag)
    loop.assert_commands_safe()
    speeds = np.array([np.max(np.abs(m.data)) for m in loop.commands.all()])
    assert speeds.max() > 0.99  # it did run at the limit, and never beyond (checked above)


def _refused(loop, text, publish):
    board = loop.ctrl.board
    n = board.counter('rejected_trajectories')
    generation = loop.ctrl.tracker.generation
    publish()
    wait_for(lambda: board.counter('rejected_trajectories') == n + 1, 30.0, text)
    reason = board._values['last_rejected_trajectory']
    assert text in reason, reason
    loop.wait_diag('dlc_controller', 'WARN', text)
    assert loop.ctrl.tracker.generation == generation  # the current motion was kept
    return reason


def test_too_fast_and_badly_stamped_trajectories_are_refused(make_loop):
    """T8-T10: 10 cm in 0.1 s, a wall-clock stamp, a stale stamp; a zero stamp works."""
    loop = make_loop()
    loop.send_move(offset=(0.0, 0.0, 0.01), duration=3.0)
    loop.tracking()
    x = X0 + [0.0, 0.0, 0.005]
    print(_refused(loop, 'implied Cartesian speed',
                   lambda: loop.send_trajectory([0.1], [x + [0.1, 0.0, 0.0]])))
    # a client without use_sim_time stamping with get_clock().now(): wall-clock time
    wall = loop.probe.get_clock().now().to_msg()
    print(_refused(loop, 'ahead of the controller\'s clock', lambda: loop.send_trajectory(
        [0.0, 1.0], [x, x + [0.0, 0.01, 0.0]], stamp=wall)))
    assert 'wall clock' in loop.ctrl.board._values['last_rejected_trajectory']
    old = cv.sec_to_time(max(loop.sim_time() - 10.0, 0.0) + 1e-3)
    loop.run_for(1.05)
    print(_refused(loop, 'behind the controller\'s clock', lambda: loop.send_trajectory(
        [0.0, 1.0], [x, x + [0.0, 0.01, 0.0]], stamp=old)))
    # zero stamp: start now, always
    board = loop.ctrl.board
    n = board.counter('accepted_trajectories')
    loop.send_move(offset=(0.0, 0.01, 0.0), duration=1.0, start=X0 + [0.0, 0.0, 0.01])
    wait_for(lambda: board.counter('accepted_trajectories') == n + 1, 30.0, 'zero stamp')
    loop.assert_commands_safe()
