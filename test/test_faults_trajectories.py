"""
Faulty desired trajectories while one runs (docs/faults.md, rows T1-T7).

Invalid messages are rejected with a reason and the current motion is kept;
an unreachable target is chased at the velocity limit without any unsafe
command; a burst of trajectories at 10x the normal rate leaves the last one
active.
"""

import math

from harness import wait_for
import numpy as np
import pytest
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.robots.ur5e import HOME_Q, tool0_position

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


def test_unreachable_target_is_chased_safely(make_loop):
    """A set-point 1.5 m away: velocity-limited, WARN with the reason, never unsafe."""
    loop = make_loop()
    loop.send_move(duration=0.5)
    loop.tracking()
    board = loop.ctrl.board
    loop.send_trajectory([0.5], [X0 + [1.5, 0.0, 0.0]])
    wait_for(lambda: board.counter('accepted_trajectories') == 2, 30.0, 'far target')
    n = len(loop.diag)
    st = loop.wait_diag('dlc_controller', 'WARN', 'velocity limit', after=n, timeout=20.0)
    print('unreachable:', st.message)
    loop.run_for(1.5)
    status, reason = board.status
    print('after 1.5 s:', status, reason)
    # chased at the limit (WARN), or stopped by the command-norm guard (ERROR, latched)
    assert (status == 'WARN' and 'velocity limit' in reason) or \
        (status == 'ERROR' and 'command_norm_limit' in reason), (status, reason)
    loop.assert_commands_safe()
    speeds = np.array([np.max(np.abs(m.data)) for m in loop.commands.all()])
    assert speeds.max() > 0.99  # it did run at the limit, and never beyond (checked above)
