"""
Trajectory subscription QoS (docs/interface.md): any publisher matches, events are reported.

The subscription is RELIABLE + VOLATILE, depth 10 (ros2_controllers'
convention), so a plain ``create_publisher(MultiDOFJointTrajectory, topic, 10)``
is heard; ``trajectory_durability: transient_local`` is the option for
latched plans.  A publisher whose QoS cannot match is logged by the node
naming the policy and counted on /diagnostics.
"""

from controller_support import FakeRobot, make_controller
from harness import wait_for
import pytest
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.ros import conversions as cv
from dlc_ros.ros.qos import TRAJECTORY_PUB_QOS
from dlc_ros.robots.ur5e import tool0_position

pytestmark = pytest.mark.ros
TOPIC = '/dlc_controller/trajectory'


def _move(robot, dz=0.002):
    x0 = tool0_position(robot.q)
    return cv.trajectory_msg([0.0, 0.5], [x0, x0 + [0.0, 0.0, dz]])


def _values(st):
    return {kv.key: kv.value for kv in st.values}


def test_plain_publisher_with_depth_10_is_heard(ros):
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    # what a new ROS user writes: default QoS (RELIABLE, VOLATILE), depth 10
    pub = ros.node('plain_user').create_publisher(MultiDOFJointTrajectory, TOPIC, 10)
    wait_for(lambda: pub.get_subscription_count() > 0, 10.0, 'the controller to match')
    pub.publish(_move(robot))
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 10.0, 'accepted')
    for _ in range(3):
        robot.send()
    assert node.tracker.active and node.board.counter('steps') >= 2  # it tracks it
    assert node.board.counter('incompatible_qos') == 0


def test_incompatible_publisher_is_logged_and_counted(ros):
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    ros.node('best_effort_user').create_publisher(MultiDOFJointTrajectory, TOPIC, best_effort)
    wait_for(lambda: node.board.counter('incompatible_qos') >= 1, 10.0,
             'the incompatible-QoS event')
    st = robot.wait_diag(lambda s: 'RELIABILITY' in _values(s).get('last_incompatible_qos', ''))
    assert _values(st)['last_incompatible_qos'] == f'{TOPIC}: RELIABILITY'
    assert int(_values(st)['incompatible_qos']) >= 1


def test_transient_local_option_gets_a_latched_plan_and_reports_volatile_publishers(ros):
    latched = ros.node('latched_planner').create_publisher(MultiDOFJointTrajectory, TOPIC,
                                                           TRAJECTORY_PUB_QOS)
    robot = FakeRobot(ros)
    latched.publish(_move(robot))  # before any controller exists
    node = make_controller(ros, trajectory_durability='transient_local')
    assert node.io.trajectory_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 10.0,
             'the latched trajectory')
    # a volatile publisher cannot serve a transient-local subscription: reported
    ros.node('plain_user').create_publisher(MultiDOFJointTrajectory, TOPIC, 10)
    wait_for(lambda: node.board.counter('incompatible_qos') >= 1, 10.0,
             'the incompatible-QoS event')
    assert 'DURABILITY' in node.board._values['last_incompatible_qos']


def test_unknown_durability_is_refused(ros):
    with pytest.raises(Exception, match='trajectory_durability'):
        make_controller(ros, trajectory_durability='latched')
