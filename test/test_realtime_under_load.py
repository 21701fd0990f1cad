"""
The controller under a CPU hog (one busy process per core), on real topics.

A burst of joint states and poses arrives faster than a loaded machine can
step them.  Late states may be answered or skipped, but every answer is the
maths of the state it carries the stamp of: stamps increase, and the
position in each answer (desired + tracking error) is the pose sent for
that state or one at most ``pose_max_age`` older -- never an older state's
result sent again as a newer one's.  Then the states stop (a stall) and the
watchdog still zeroes the command.  No timing is asserted.
"""

from controller_support import FakeRobot, make_controller
from geometry_msgs.msg import PointStamped, Vector3Stamped
from harness import Collector, wait_for
import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy

from dlc_ros.bench.pipeline import CpuHog
from dlc_ros.robots.ur5e import tool0_position
from dlc_ros.ros import conversions as cv

pytestmark = pytest.mark.ros

BURST = 150
DT = 0.002
POSE_MAX_AGE = 0.05


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_late_states_are_answered_or_skipped_never_stale_and_watchdog_zeroes(ros):
    node = make_controller(ros, kp_initial=2.0, kp_final=2.0, pose_max_age=POSE_MAX_AGE,
                           joint_state_timeout=0.5, pose_timeout=0.5)
    robot = FakeRobot(ros)
    errors, desired = Collector(), Collector()
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    robot.node.create_subscription(Vector3Stamped, '/dlc_controller/tracking_error', errors,
                                   deep)
    robot.node.create_subscription(PointStamped, '/dlc_controller/desired_position', desired,
                                   deep)
    robot.wait_connected()
    x0 = tool0_position(robot.q)
    robot.traj_pub.publish(cv.trajectory_msg([0.0, 30.0], [x0, x0], [np.zeros(3)] * 2))
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 30, 'trajectory')
    robot.send(timeout=30.0)
    first = robot.t
    sent = {}                                  # stamp -> pose position sent with it
    poses = {round(first, 6): x0}              # every pose, also the one before the burst
    with CpuHog():
        for i in range(BURST):
            x = x0 + np.array([1e-5 * i, 0.0, 0.0])
            robot.send(dt=DT, x=x, expect_reply=False)
            sent[round(robot.t, 6)] = poses[round(robot.t, 6)] = x
        # a stall: no more states; the watchdog must zero the command even under load
        n = node.board.counter('watchdog_zeros')
        wait_for(lambda: node.board.counter('watchdog_zeros') > n, 60.0, 'watchdog zeroes')
        wait_for(lambda: len(robot.commands) and not np.any(robot.commands.last().data),
                 60.0, 'a zero command after the stall')
    answers = [m for m in errors.all() if _stamp(m) > first + 1e-9]
    assert answers, 'no state of the burst was answered'
    stamps = [_stamp(m) for m in answers]
    assert all(b > a for a, b in zip(stamps, stamps[1:])), 'answers out of order or repeated'
    by_stamp = {round(_stamp(m), 6): m for m in desired.all()}
    for msg, t in zip(answers, stamps):
        assert round(t, 6) in sent, f'an answer stamped {t} that no state carried'
        d = by_stamp[round(t, 6)].point
        x_used = np.array([d.x + msg.vector.x, d.y + msg.vector.y, d.z + msg.vector.z])
        # the pose of this state, or one sent at most pose_max_age before it
        ok = [s for s, x in poses.items() if t - POSE_MAX_AGE - 1e-9 <= s <= t + 1e-9
              and np.allclose(x, x_used, atol=1e-9)]
        assert ok, f'answer at {t} used position {x_used}, not a pose of its window'
    assert len(answers) <= BURST
