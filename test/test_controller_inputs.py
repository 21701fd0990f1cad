"""Controller node over real topics: input gates, joint mapping, idle, watchdog."""

import time

from controller_support import FakeRobot, make_controller
from diagnostic_msgs.msg import DiagnosticStatus
from harness import wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter

from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.controller import DeepJacobianController
from dlc_ros.robots.ur5e import JOINT_NAMES, tool0_position

pytestmark = pytest.mark.ros

ERROR, WARN = DiagnosticStatus.ERROR, DiagnosticStatus.WARN


@pytest.fixture
def rig(ros):
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    return node, robot


@pytest.fixture
def lean_rig(ros_lean):
    """Give the rig spinning under the nodes' own executor (dlc_ros.ros.lean_executor)."""
    node = make_controller(ros_lean)
    robot = FakeRobot(ros_lean)
    robot.wait_connected()
    return node, robot


def _assert_zero(cmd):
    assert cmd.shape == (6,)
    np.testing.assert_array_equal(cmd, np.zeros(6))


def test_idle_holds_position(rig):
    node, robot = rig
    _assert_zero(robot.send())
    assert node.board.status == ('OK', 'idle: no trajectory received, holding position')
    robot.wait_diag(lambda st: st.level == DiagnosticStatus.OK and 'idle' in st.message
                    and st.hardware_id == 'ur5e')


def test_steps_match_the_core_with_reordered_and_extra_joints(rig):
    node, robot = rig
    x0 = tool0_position(robot.q)
    goal = x0 + [0.0, 0.0, 0.002]
    robot.send_trajectory([0.0], [goal])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    ref = DeepJacobianController(ControllerConfig(), 3, 3)
    names = ['gripper_joint', 'wrist_3_joint', 'elbow_joint', 'shoulder_pan_joint',
             'wrist_1_joint', 'shoulder_lift_joint', 'wrist_2_joint']
    qdot = np.zeros(6)
    for k in range(3):
        cmd = robot.send(qdot=qdot, names=names)
        x = tool0_position(robot.q)
        if k == 0:
            ref.reset(x)
        res = ref.step(robot.q[:3], qdot[:3], x, goal, np.zeros(3), 0.002, 0.002 * k)
        assert res.ok
        np.testing.assert_allclose(cmd[:3], res.qdot, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(cmd[3:], 0.0)
        assert np.any(cmd[:3] != 0.0)
        qdot = cmd
        robot.q = robot.q + cmd * 0.002
    np.testing.assert_allclose([robot.desired.last().point.x, robot.desired.last().point.z],
                               [goal[0], goal[2]])
    assert robot.desired.last().header.frame_id == 'base'


def test_missing_joint_gives_zero_and_error_then_recovers(rig):
    node, robot = rig
    robot.send_trajectory([0.0], [tool0_position(robot.q)])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    _assert_zero(robot.send(names=[n for n in JOINT_NAMES if n != 'elbow_joint']))
    assert node.board.status[0] == 'ERROR'
    robot.wait_diag(lambda st: st.level == ERROR and 'elbow_joint' in st.message,
                    what='ERROR naming the missing joint')
    robot.send()
    assert node.board.status[0] in ('OK', 'WARN')
    assert node.board.counter('rejected_joint_states') == 1


@pytest.mark.parametrize('where', ['position', 'velocity', 'pose'])
def test_non_finite_input_gives_zero_and_error(rig, where):
    node, robot = rig
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    assert np.any(robot.send() != 0.0)
    if where == 'position':
        q = robot.q.copy()
        q[1] = np.nan
        cmd = robot.send(q=q, x=tool0_position(robot.q))
    elif where == 'velocity':
        cmd = robot.send(qdot=[0.0, 0.0, np.inf, 0.0, 0.0, 0.0])
    else:
        robot.pose_pub.publish(robot.pose(robot.t + 0.001, [np.nan, 0.0, 0.0]))
        wait_for(lambda: node.board.counter('rejected_poses') == 1
                 and not any(robot.commands.last().data), 5, 'pose rejected, zero command')
        cmd = np.array(robot.commands.last().data)
    _assert_zero(cmd)
    robot.wait_diag(lambda st: st.level == ERROR and 'non-finite' in st.message,
                    what='ERROR for non-finite input')
    assert np.any(robot.send() != 0.0)  # the node kept running
    assert node.board.status[0] != 'ERROR'


def test_bad_dt_gives_zero_and_warn(rig):
    node, robot = rig
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    # repeated stamp (dt = 0) soon after the answer (a burst): counted and reported,
    # not answered (a lockstep simulator would advance twice); the next fresh
    # state gets one answer
    assert node.set_parameters([Parameter('repeat_answer_gap', value=10.0)])[0].successful
    assert np.any(robot.send() != 0.0)
    robot.send(stamp=robot.t, expect_reply=False)
    wait_for(lambda: node.board.counter('rejected_dt') == 1, 5, 'repeated state counted')
    n = len(robot.commands)
    assert np.any(robot.send() != 0.0)
    assert len(robot.commands) == n + 1
    # a re-send after a gap (the simulator got no answer): the same command again
    assert node.set_parameters([Parameter('repeat_answer_gap', value=0.001)])[0].successful
    last = np.array(robot.commands.last().data)
    time.sleep(0.01)  # the gap the re-sending simulator leaves (stimulus, not a wait)
    np.testing.assert_array_equal(robot.send(stamp=robot.t), last)
    assert node.board.counter('reanswered_states') == 1
    _assert_zero(robot.send(dt=1.0))  # gap > dt_max
    assert 'dt_max' in node.board.status[1]
    robot.wait_diag(lambda st: st.level == WARN and 'dt' in st.message)
    assert np.any(robot.send() != 0.0)
    # a clock that jumps backwards drops the trajectory (docs/faults.md C1): zeros, hold
    _assert_zero(robot.send(stamp=robot.t - 0.01))
    assert node.board.counter('dropped_trajectories') == 1 and not node.tracker.active
    _assert_zero(robot.send())  # and it never resumes by itself
    assert 'trajectory dropped' in node.board.status[1]


@pytest.mark.parametrize('which', ['rig', 'lean_rig'])
def test_pose_synchronisation_and_stale_pose(which, request):
    node, robot = request.getfixturevalue(which)
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    # joint state first: the controller waits for the pose with the same stamp
    assert np.any(robot.send(pose_first=False) != 0.0)
    # poses stop: each joint state waits, and is stepped when the next one comes
    # with the latest pose, which ages until it is stale (pose_max_age 0.05 s)
    n = len(robot.commands)
    for _ in range(3):
        robot.t += 0.03
        robot.js_pub.publish(robot.joint_state(robot.t, robot.q, np.zeros(6)))
    wait_for(lambda: len(robot.commands) >= n + 2, 5, 'two flushed steps')
    cmds = [np.array(m.data) for m in robot.commands.all()[n:]]
    assert np.any(cmds[0] != 0.0)  # pose 0.03 s old: still used
    _assert_zero(cmds[1])  # 0.06 s old: stale
    assert 'older than the joint state' in node.board.status[1]
    assert node.board.status[0] == 'WARN'
    robot.send()  # may first flush the waiting state with the stale pose
    assert np.any(robot.send() != 0.0)


def test_watchdog_publishes_zero_and_warns(ros):
    node = make_controller(ros, joint_state_timeout=0.3)
    robot = FakeRobot(ros)
    robot.wait_connected()
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    assert np.any(robot.send() != 0.0)
    st = robot.wait_diag(lambda st: st.level == WARN and 'no joint state' in st.message,
                         what='watchdog WARN')
    assert 'watchdog' in st.message
    _assert_zero(np.array(robot.commands.last().data))
    assert node.board.counter('watchdog_zeros') >= 1


def test_outputs_are_stamped_and_labelled(ros):
    from geometry_msgs.msg import Vector3Stamped
    from harness import Collector
    from std_msgs.msg import Float64MultiArray
    node = make_controller(ros)
    robot = FakeRobot(ros)
    got = {name: Collector() for name in ('l1', 'l2', 'error', 'state')}
    for name, topic, kind in (('l1', '/dlc_controller/estimated_error/l1', Vector3Stamped),
                              ('l2', '/dlc_controller/estimated_error/l2', Vector3Stamped),
                              ('error', '/dlc_controller/tracking_error', Vector3Stamped),
                              ('state', '/dlc_controller/learning_state', Float64MultiArray)):
        robot.node.create_subscription(kind, topic, got[name], 10)
    robot.wait_connected()
    wait_for(lambda: all(robot.node.count_publishers(t) for t in (
        '/dlc_controller/estimated_error/l2', '/dlc_controller/learning_state')), 5, 'graph')
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    wait_for(lambda: bool(np.any(robot.send() != 0.0)) and all(len(c) for c in got.values()),
             5, 'one step on every output')
    state = got['state'].last()
    assert [d.label for d in state.layout.dim] == node.core.learning_state_labels()
    assert len(state.data) == len(state.layout.dim) and 'kp' in node.core.learning_state_labels()
    err = got['error'].last()
    assert err.header.frame_id == 'base'
    assert err.header.stamp == robot.desired.last().header.stamp
    assert abs(err.vector.z + 0.001) < 1e-9  # x - x_d


def test_non_finite_core_result_gives_zero_and_error_until_reset(ros):
    from std_srvs.srv import Trigger
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    assert np.any(robot.send() != 0.0)
    with node._lock:
        node.core.network.W[1][0, 0, 0] = np.nan  # a diverged weight
    _assert_zero(robot.send())
    _assert_zero(robot.send())
    assert node.board.status[0] == 'ERROR'
    robot.wait_diag(lambda st: st.level == ERROR, what='ERROR for non-finite weights')
    client = robot.node.create_client(Trigger, '/dlc_controller/reset_learning')
    assert client.wait_for_service(timeout_sec=5.0)
    fut = client.call_async(Trigger.Request())
    wait_for(fut.done, 5.0, 'reset_learning')
    assert fut.result().success
    assert np.any(robot.send() != 0.0)


def test_error_then_warn_and_internal_exception_keep_node_running(rig):
    node, robot = rig
    robot.send_trajectory([0.0], [tool0_position(robot.q) + [0.0, 0.0, 0.001]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    _assert_zero(robot.send(names=JOINT_NAMES[1:]))  # ERROR: missing joint
    _assert_zero(robot.send(dt=1.0))  # then WARN from the same logging helper
    assert node.board.status[0] == 'WARN'

    def broken(*args, **kwargs):
        raise RuntimeError('simulated bug')
    real, node.core.step = node.core.step, broken
    _assert_zero(robot.send())
    assert node.board.counter('internal_errors') >= 1
    node.core.step = real
    assert np.any(robot.send() != 0.0)


def test_learning_state_stamped_and_markers(ros):
    from harness import Collector
    from sensor_msgs.msg import JointState
    from visualization_msgs.msg import MarkerArray
    from dlc_ros.ros import markers as mk
    node = make_controller(ros, learning_enabled=False)  # q fixed too: J_hat constant
    robot = FakeRobot(ros)
    stamped, drawn = Collector(), Collector()
    robot.node.create_subscription(JointState, '/dlc_controller/learning_state_stamped',
                                   stamped, 10)
    robot.node.create_subscription(MarkerArray, '/dlc_controller/markers', drawn, 50)
    robot.wait_connected()
    wait_for(lambda: robot.node.count_publishers('/dlc_controller/markers'), 5, 'graph')
    x0 = tool0_position(robot.q)
    robot.send_trajectory([0.0, 1.0], [x0, x0 + [0.0, 0.0, 0.01]])
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    for _ in range(60):  # 0.12 s of stamps at 2 ms: 4 marker publications at 30 Hz
        robot.send()
    wait_for(lambda: len(stamped) and len(drawn) >= 4, 5, 'stamped state and markers')
    state = stamped.last()
    assert list(state.name) == node.core.learning_state_labels()
    assert len(state.position) == len(state.name)
    assert state.header.stamp == robot.desired.last().header.stamp
    by_ns = {m.ns: m for arr in drawn.all() for m in arr.markers}
    assert {'desired_path', 'desired', 'jacobian_learned'} <= set(by_ns)
    path = by_ns['desired_path']
    assert path.header.frame_id == 'base' and len(path.points) == 2
    assert path.points[-1].z == pytest.approx(x0[2] + 0.01)
    J = node.last_result.jacobian
    diameters, _ = mk.ellipsoid_axes(J)
    ell = by_ns['jacobian_learned']
    assert ell.type == ell.SPHERE and ell.scale.z > 0.0
    assert [ell.scale.x, ell.scale.y, ell.scale.z] == pytest.approx(diameters.tolist())
    centre = ell.pose.position
    assert [centre.x, centre.y, centre.z] == pytest.approx(x0.tolist())
