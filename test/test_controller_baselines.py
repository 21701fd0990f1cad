"""Controller node hosting the issue-8 baselines (``controller_type``), on real topics."""

from controller_support import FakeRobot, make_controller
from harness import wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.nodes.controller_node import ControllerNode
from dlc_ros.ros import conversions as cv
from dlc_ros.robots.ur5e import position_jacobian, tool0_position

pytestmark = pytest.mark.ros


def _topics(node, kind):
    entities = node.subscriptions if kind == 'sub' else node.publishers
    return {e.topic_name for e in entities}


def _start(node, robot, goal_offset=(0.0, 0.0, 0.005)):
    """Send a 0.5 s move from the current position and wait for its acceptance."""
    x0 = tool0_position(robot.q)
    robot.traj_pub.publish(cv.trajectory_msg([0.0, 0.5], [x0, x0 + np.array(goal_offset)],
                                             [np.zeros(3), np.zeros(3)]))
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory accepted')


def _rig(ros, **params):
    node = make_controller(ros, kp_initial=5.0, kp_final=5.0, **params)
    robot = FakeRobot(ros)
    robot.wait_connected()
    return node, robot


def _run(robot, steps):
    """Step the kinematic arm on the commands; return them (steps, 6)."""
    cmd = robot.send()
    out = [cmd]
    for _ in range(steps):
        cmd = robot.step_kinematic(cmd)
        out.append(cmd)
    return np.array(out)


def test_known_jacobian_zero_until_sim_jacobian_then_tracks(ros):
    node, robot = _rig(ros, controller_type='known_jacobian')
    assert '/sim/jacobian' in _topics(node, 'sub')
    _start(node, robot)
    for _ in range(3):
        cmd = robot.send()
        assert np.all(cmd == 0.0)
    assert node.board.status == ('WARN', 'known_jacobian: no /sim/jacobian received yet')
    pub = robot.node.create_publisher(
        Float64MultiArray, '/sim/jacobian',
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    wait_for(lambda: pub.get_subscription_count() > 0, 10, '/sim/jacobian discovery')
    # a wrong-sized message is refused, not used
    pub.publish(Float64MultiArray(data=[1.0] * 9))
    wait_for(lambda: node.board.counter('rejected_jacobians') == 1, 5, 'bad jacobian refused')
    assert not node.sim_jacobian.ready
    J = position_jacobian(robot.q)                         # (3, 6), UR order
    pub.publish(Float64MultiArray(data=J.ravel().tolist()))
    wait_for(lambda: node.sim_jacobian.ready, 5, 'jacobian received')
    np.testing.assert_array_equal(node.sim_jacobian.J, J[:, :3])
    cmds = _run(robot, 30)
    assert np.all(np.isfinite(cmds)) and np.any(np.abs(cmds[:, :3]) > 0.0)
    assert np.all(cmds[:, 3:] == 0.0)
    assert node.board.counter('steps') >= 30


@pytest.mark.parametrize('kind', ['adaptive_jacobian', 'frozen_network', 'broyden'])
def test_baseline_steps_and_publishes_finite_commands(ros, tmp_path, kind):
    weights = str(tmp_path / 'w.npz')
    DeepJacobianController(None, 3, 3).save(weights)
    node, robot = _rig(ros, controller_type=kind, weights_file=weights)
    assert '/sim/jacobian' not in _topics(node, 'sub')
    has_modules = kind == 'frozen_network'
    assert ('/dlc_controller/estimated_error/l1' in _topics(node, 'pub')) == has_modules
    _start(node, robot)
    cmds = _run(robot, 30)
    assert np.all(np.isfinite(cmds)) and np.any(np.abs(cmds[:, :3]) > 0.0)
    assert np.all(cmds[:, 3:] == 0.0)
    assert node.board.counter('steps') >= 30
    assert node.last_result.ok
    if kind == 'frozen_network':
        assert node.core.learning_enabled is False
        ok, _ = node.set_paused(False)                   # resume must not unfreeze it
        assert ok and node.core.learning_enabled is False
    if kind == 'adaptive_jacobian':
        for fn in (node.save_weights, node.load_weights, node.reset_learning):
            ok, message = fn()
            assert not ok and 'not supported' in message and 'adaptive_jacobian' in message


def test_broyden_starts_from_the_network_jacobian_at_the_first_state(ros):
    node, robot = _rig(ros, controller_type='broyden')
    _start(node, robot)
    robot.send()                                         # first stepped state: seeds only
    expected = DeepJacobianController(node.config, 3, 3).jacobian(robot.q[:3])
    np.testing.assert_allclose(node.core.J, expected, rtol=1e-12, atol=1e-15)


def test_invalid_controller_type_is_refused_at_start(ros):
    with pytest.raises(ValueError, match="controller_type='pid' is not one of"):
        ControllerNode(context=ros.context,
                       parameter_overrides=[Parameter('controller_type', value='pid')])


@pytest.mark.parametrize('kind', ['broyden', 'rls'])
def test_pose_noise_std_reaches_the_secant_estimators(ros, kind):
    """The node's pose_noise_std (the sensor's datasheet) is A4's measurement_noise."""
    from dlc_ros.core.baselines.secant_estimation import INCREMENT_SNR
    node = make_controller(ros, controller_type=kind, pose_noise_std=0.0002)
    assert node.core.min_displacement == pytest.approx(INCREMENT_SNR * 0.0002)
    exact = make_controller(ros, controller_type=kind)
    assert exact.core.min_displacement == 0.0


def test_pose_noise_std_out_of_range_is_refused(ros):
    with pytest.raises(Exception, match='pose_noise_std'):
        make_controller(ros, pose_noise_std=0.5)
