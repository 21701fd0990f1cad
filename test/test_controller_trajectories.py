"""Controller node: trajectory acceptance, rejection, replacement and hold (real topics)."""

from controller_support import FakeRobot, make_controller
from diagnostic_msgs.msg import DiagnosticStatus
from harness import wait_for
import numpy as np
import pytest

from dlc_ros.ros import conversions as cv
from dlc_ros.robots.ur5e import tool0_position

pytestmark = pytest.mark.ros


def _desired(robot):
    p = robot.desired.last().point
    return np.array([p.x, p.y, p.z])


def _accepted(node, n):
    wait_for(lambda: node.board.counter('accepted_trajectories') == n, 5, f'{n} accepted')


def _good(robot, goal):
    return cv.trajectory_msg([0.0, 0.5], [tool0_position(robot.q), goal],
                             [np.zeros(3), np.zeros(3)])


def _drop_points(m):
    m.points = []


def _nan_position(m):
    m.points[1].transforms[0].translation.y = float('nan')


def _inf_velocity(m):
    m.points[0].velocities[0].linear.z = float('inf')


def _equal_times(m):
    m.points[1].time_from_start = m.points[0].time_from_start


def _wrong_frame(m):
    m.header.frame_id = 'world'


def _empty_frame(m):
    m.header.frame_id = ''


def _wrong_joint(m):
    m.joint_names = ['wrist_3_link']


def _no_transform(m):
    m.points[1].transforms = []


def _mixed_velocities(m):
    m.points[1].velocities = []


BAD = [_drop_points, _nan_position, _inf_velocity, _equal_times, _wrong_frame,
       _empty_frame, _wrong_joint, _no_transform, _mixed_velocities]


@pytest.fixture
def rig(ros):
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    return node, robot


def test_bad_trajectories_are_rejected_and_motion_kept(rig):
    node, robot = rig
    x0 = tool0_position(robot.q)
    goal = x0 + [0.0, 0.0, 0.001]
    robot.traj_pub.publish(_good(robot, goal))
    _accepted(node, 1)
    for _ in range(3):
        robot.send()
    before = _desired(robot)
    for i, mutate in enumerate(BAD):
        msg = _good(robot, x0 + [0.05, 0.05, 0.05])
        mutate(msg)
        robot.traj_pub.publish(msg)
        wait_for(lambda: node.board.counter('rejected_trajectories') == i + 1, 5,
                 f'rejection of {mutate.__name__}')
    assert node.board.counter('accepted_trajectories') == 1
    robot.send()
    now = _desired(robot)
    # still on the first trajectory: moving along z towards goal, never towards +x/+y
    assert now[2] > before[2]
    np.testing.assert_allclose(now[:2], x0[:2], atol=1e-12)
    robot.wait_diag(lambda st: st.level == DiagnosticStatus.WARN
                    and 'trajectory rejected' in st.message, what='rejection on /diagnostics')

    def counted(st):
        values = {kv.key: kv.value for kv in st.values}
        return values.get('rejected_trajectories') == str(len(BAD)) and \
            'velocities must be given' in values['last_rejected_trajectory']
    robot.wait_diag(counted, what='rejection count and reason on /diagnostics')


def test_new_trajectory_replaces_current_smoothly_and_final_is_held(rig):
    node, robot = rig
    x0 = tool0_position(robot.q)
    robot.traj_pub.publish(_good(robot, x0 + [0.0, 0.0, 0.01]))
    _accepted(node, 1)
    for _ in range(20):
        robot.send(dt=0.01)
    mid = _desired(robot)
    # replacement whose first point is in the future: starts from the current desired
    target = x0 + [0.01, 0.0, 0.0]
    robot.send_trajectory([0.2], [target])
    _accepted(node, 2)
    robot.send(dt=0.001)
    np.testing.assert_allclose(_desired(robot), mid, atol=2e-4)
    for _ in range(30):
        robot.send(dt=0.01)
    np.testing.assert_allclose(_desired(robot), target, atol=1e-12)
    assert node.board.status[1].startswith('holding final position')


def test_single_point_is_a_setpoint(rig):
    node, robot = rig
    target = tool0_position(robot.q) + [0.0, 0.001, 0.0]
    robot.send_trajectory([0.0], [target])
    _accepted(node, 1)
    robot.send()
    np.testing.assert_allclose(_desired(robot), target, atol=1e-12)


def test_rejection_is_logged_at_the_level_diagnostics_report(rig, capfd):
    node, robot = rig
    msg = _good(robot, tool0_position(robot.q) + [0.0, 0.0, 0.01])
    _wrong_frame(msg)
    robot.traj_pub.publish(msg)
    wait_for(lambda: node.board.counter('rejected_trajectories') == 1, 5, 'the rejection')
    # the level /diagnostics reports for the rejection (its last_event entry)
    level = node.board.value('last_event').split(':')[0]
    assert level == 'WARN'
    lines = [ln for ln in capfd.readouterr().err.splitlines() if 'trajectory rejected' in ln]
    assert lines and all(ln.startswith(f'[{level}]') for ln in lines), (level, lines)


def test_trajectory_before_any_state_is_checked_when_it_would_start(ros):
    """Received before the controller knows its clock: the stamp check runs at take-over."""
    node = make_controller(ros)
    robot = FakeRobot(ros)
    x0 = tool0_position(robot.q)
    # stamped 1000 s after the first joint state the robot will send (t = 1.002 s)
    robot.send_trajectory([0.0, 0.5], [x0, x0 + [0.0, 0.0, 0.002]], stamp=cv.sec_to_time(1001.0))
    _accepted(node, 1)  # the message checks passed; the clock is not known yet
    robot.wait_connected()
    robot.send()
    wait_for(lambda: node.board.counter('rejected_trajectories') == 1, 5, 'the refusal')
    reason = node.board.value('last_rejected_trajectory')
    assert 'ahead of the controller\'s clock' in reason, reason
    assert not node.tracker.started
    np.testing.assert_array_equal(robot.send(), np.zeros(6))
