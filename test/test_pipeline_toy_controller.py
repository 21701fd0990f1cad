"""
Adding a controller is one file: this one.

``ToyGainController`` below is a whole new controller (a scalar gain on a
fixed Jacobian, learned from the tracking error).  Registering it is all it
takes: the shared pipeline gives it the input gate, the guards and the
latches, the controller node hosts it by ``controller_type`` (on real
topics), and nothing else in the package knows its name.
"""

from controller_support import FakeRobot, make_controller
from harness import wait_for
import numpy as np
import pytest

from dlc_ros.core import registry
from dlc_ros.core.config import ControllerConfig
from dlc_ros.core.pipeline import LEARNING, StepPipeline
from dlc_ros.nodes.controller_choice import build_controller
from dlc_ros.robots.ur5e import HOME_Q, JOINT_NAMES, position_jacobian, tool0_position
from dlc_ros.ros import conversions as cv

J_HOME = position_jacobian(HOME_Q)[:, :3]


@registry.register('toy_gain', 'test only: a learned scalar gain on the home Jacobian',
                   label='T0_toy_gain', order=1000)
class ToyGainController(StepPipeline):
    """J_hat = g J_home; g follows dg/dt = -dx . (J_home qdot) (a one-parameter secant)."""

    name = 'T0_toy_gain'
    capabilities = frozenset({LEARNING})

    def __init__(self, config=None, num_joints=3, task_dim=3, gain=0.5):
        super().__init__(config, num_joints, task_dim)
        self.g = np.array([gain])

    def jacobian(self, q):
        return self.g[0] * J_HOME

    def parameters(self):
        return [self.g]

    def set_parameters(self, arrays):
        self.g = np.array(arrays[0], dtype=float).reshape(1)

    def learn(self, s):
        return [self.g - s.dt_learn * 100.0 * np.array([s.dx @ (J_HOME @ s.qdot)])]


def test_the_toy_runs_through_the_pipeline_with_the_shared_guards():
    ctrl = registry.make('toy_gain', ControllerConfig.tracking())
    q, x = HOME_Q[:3], np.zeros(3)
    res = ctrl.step(q, np.zeros(3), x, np.array([0.01, 0.0, 0.0]), np.zeros(3), 0.002, 0.0)
    assert res.ok and res.qdot.shape == (3,)
    np.testing.assert_allclose(res.jacobian, 0.5 * J_HOME)
    assert ctrl.learning_state_labels()[0] == 'weight_norm/P1'
    assert len(ctrl.learning_state_labels()) == len(res.learning_state())
    # the input gate is the pipeline's: NaN is an ERROR that does not latch
    bad = ctrl.step(q, np.zeros(3), [np.nan] * 3, x, np.zeros(3), 0.002, 0.0)
    assert bad.status == 'ERROR' and np.all(bad.qdot == 0.0)
    # an update over weight_norm_limit latches, as for every other controller
    ctrl.set_config(ctrl.config.replace(weight_norm_limit=0.5))
    res = ctrl.step(q, np.ones(3), x, np.array([0.01, 0.0, 0.0]), np.zeros(3), 0.002, 0.0)
    assert res.status == 'ERROR' and 'after update' in res.reason
    assert ctrl.g[0] == 0.5 and ctrl.fault


def test_the_toy_is_selectable_without_any_other_change():
    assert 'toy_gain' in registry.names()
    core, sim_jacobian, seed = build_controller('toy_gain', ControllerConfig.tracking(),
                                                JOINT_NAMES, JOINT_NAMES[:3])
    assert isinstance(core, ToyGainController) and sim_jacobian is None and seed is None


@pytest.mark.ros
def test_the_controller_node_hosts_the_toy_on_real_topics(ros):
    node = make_controller(ros, controller_type='toy_gain', kp_initial=5.0, kp_final=5.0)
    assert isinstance(node.core, ToyGainController)
    robot = FakeRobot(ros)
    robot.wait_connected()
    x0 = tool0_position(robot.q)
    robot.traj_pub.publish(cv.trajectory_msg([0.0, 0.5], [x0, x0 + [0.0, 0.0, 0.005]],
                                             [np.zeros(3), np.zeros(3)]))
    wait_for(lambda: node.board.counter('accepted_trajectories') == 1, 5, 'trajectory')
    cmd = robot.send()
    for _ in range(20):
        cmd = robot.step_kinematic(cmd)
    assert node.board.counter('steps') >= 20 and node.last_result.ok
    assert np.any(np.abs(cmd[:3]) > 0.0) and np.all(cmd[3:] == 0.0)
    assert node.last_result.learning_applied
    # services follow the capabilities: no weights file for the toy
    ok, message = node.save_weights()
    assert not ok and 'not supported' in message
