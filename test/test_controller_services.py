"""Controller node: weights services, pause, parameter vetting, shutdown zeros."""

import signal

from controller_support import FakeRobot, make_controller
from harness import NodeProcess, wait_for
import numpy as np
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from std_srvs.srv import SetBool, Trigger

from dlc_ros.robots.ur5e import tool0_position

pytestmark = pytest.mark.ros


def _call(ros, srv_type, name, request):
    probe = ros.node('service_probe_' + name.strip('/').replace('/', '_'))
    client = probe.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=10.0), f'{name} not available'
    future = client.call_async(request)
    wait_for(future.done, 10.0, f'{name} response')
    return future.result()


def _learn(node, robot, steps=30):
    """Run a few closed-loop kinematic steps towards a point 5 mm away."""
    robot.send_trajectory([0.0, 0.2], [tool0_position(robot.q),
                                       tool0_position(robot.q) + [0.0, 0.0, 0.005]])
    n = node.board.counter('accepted_trajectories')
    wait_for(lambda: node.board.counter('accepted_trajectories') > n - 1 and
             node.tracker.active, 5, 'trajectory')
    cmd = robot.send()
    for _ in range(steps):
        cmd = robot.step_kinematic(cmd)
    return cmd


def test_save_restart_load_gives_same_jacobian(ros, tmp_path):
    path = str(tmp_path / 'w.npz')
    node = make_controller(ros, autosave_path=path)
    robot = FakeRobot(ros)
    robot.wait_connected()
    q = robot.q[:3].copy()
    j_init = node.core.jacobian(q)
    _learn(node, robot)
    j_learned = node.core.jacobian(q)
    assert np.abs(j_learned - j_init).max() > 1e-9  # learning changed the weights
    res = _call(ros, Trigger, '/dlc_controller/save_weights', Trigger.Request())
    assert res.success, res.message
    ros.executor.remove_node(node)
    node.destroy_node()
    ros._nodes.remove(node)
    # a restarted node with another seed, loading the file, has the learned J_hat
    node2 = make_controller(ros, weights_file=path, init_seed=7)
    np.testing.assert_array_equal(node2.core.jacobian(q), j_learned)
    # reset_learning reloads the file; load_weights too; both succeed
    for name in ('reset_learning', 'load_weights'):
        res = _call(ros, Trigger, f'/dlc_controller/{name}', Trigger.Request())
        assert res.success, res.message
        np.testing.assert_array_equal(node2.core.jacobian(q), j_learned)


def test_service_failures_have_reasons(ros, tmp_path):
    make_controller(ros)
    res = _call(ros, Trigger, '/dlc_controller/save_weights', Trigger.Request())
    assert not res.success and 'autosave_path' in res.message
    res = _call(ros, Trigger, '/dlc_controller/load_weights', Trigger.Request())
    assert not res.success and 'weights_file' in res.message
    bad = tmp_path / 'bad.npz'
    bad.write_bytes(b'not a weights file')
    node = ros._nodes[0]
    assert node.set_parameters([Parameter('weights_file', value=str(bad))])[0].successful
    res = _call(ros, Trigger, '/dlc_controller/load_weights', Trigger.Request())
    assert not res.success and 'cannot load' in res.message


def test_pause_gives_zero_and_freezes_learning(ros):
    node = make_controller(ros)
    robot = FakeRobot(ros)
    robot.wait_connected()
    assert np.any(_learn(node, robot, steps=5) != 0.0)
    res = _call(ros, SetBool, '/dlc_controller/pause', SetBool.Request(data=True))
    assert res.success
    weights = [w.copy() for w in node.core.network.arrays()]
    for _ in range(5):
        np.testing.assert_array_equal(robot.send(), np.zeros(6))
    for a, b in zip(weights, node.core.network.arrays()):
        np.testing.assert_array_equal(a, b)
    assert node.board.status == ('OK', 'paused')
    _call(ros, SetBool, '/dlc_controller/pause', SetBool.Request(data=False))
    robot.send()
    assert np.any(robot.send() != 0.0)


def test_invalid_parameter_update_refused_last_good_kept(ros):
    node = make_controller(ros)
    req = SetParameters.Request()
    cases = [('sat_width', 0.5, 'region_bound'),  # cross-parameter rule a <= b
             ('eta', -1.0, ''),  # out of the declared range
             ('variant', 'bogus', 'one of'),
             ('hidden_sizes', [8, 8], 'read-only'),
             ('dt_min', 0.5, 'dt_max')]
    for name, value, why in cases:
        req.parameters = [Parameter(name, value=value).to_parameter_msg()]
        res = _call(ros, SetParameters, '/dlc_controller/set_parameters', req)
        assert not res.results[0].successful, name
        assert why in res.results[0].reason, res.results[0].reason
    assert node.core.config.sat_width == 0.001 and node.core.config.eta == 0.01
    req.parameters = [Parameter('eta', value=0.02).to_parameter_msg()]
    res = _call(ros, SetParameters, '/dlc_controller/set_parameters', req)
    assert res.results[0].successful
    assert node.core.config.eta == 0.02


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_zero_command_on_shutdown(ros, sig):
    robot = FakeRobot(ros)
    proc = NodeProcess('dlc_ros.nodes.controller_node', ros_args=[
        '-p', 'joint_state_timeout:=60.0', '-p', 'pose_timeout:=60.0'])
    try:
        robot.wait_connected(timeout=20.0)
        x = tool0_position(robot.q)
        robot.send_trajectory([0.0], [x + [0.0, 0.0, 0.002]])
        # the latched trajectory arrives asynchronously: step until it is tracked
        wait_for(lambda: bool(np.any(robot.send() != 0.0)), 10.0, 'a non-zero command')
        n = len(robot.commands)
        assert proc.stop(sig=sig) == 0
        wait_for(lambda: len(robot.commands) > n, 5.0, 'zero command at shutdown')
        np.testing.assert_array_equal(robot.commands.last().data, np.zeros(6))
    finally:
        proc.stop()


def test_help_answers():
    from dlc_ros.nodes import controller_node, trajectory_node
    for mod in (controller_node, trajectory_node):
        with pytest.raises(SystemExit) as exc:
            mod.main(['--help'])
        assert exc.value.code == 0


def test_autosave_at_shutdown(ros, tmp_path):
    path = tmp_path / 'auto.npz'
    node = make_controller(ros, autosave_path=str(path))
    ros.executor.remove_node(node)
    node.destroy_node()
    ros._nodes.remove(node)
    assert path.exists()
    node2 = make_controller(ros, weights_file=str(path), init_seed=3)
    q = [0.1, 0.2, 0.3]
    from dlc_ros.core.controller import DeepJacobianController
    ref = DeepJacobianController(node2.config.replace(init_seed=0), 3, 3)
    np.testing.assert_array_equal(node2.core.jacobian(q), ref.jacobian(q))
