"""Closed loop over real topics: trajectory -> controller -> simulator (lockstep)."""

from controller_support import make_controller, pretrain_near_home
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from harness import Collector, wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter

from dlc_ros.nodes.trajectory_node import TrajectoryNode
from sim_bridge.sim_node import SimNode
from dlc_ros.robots.ur5e import HOME_Q, tool0_position

pytestmark = pytest.mark.ros


@pytest.fixture(scope='module')
def weights(tmp_path_factory):
    """Weights pre-trained near home (random init cannot track within seconds)."""
    path = str(tmp_path_factory.mktemp('weights') / 'home.npz')
    assert pretrain_near_home(path) < 0.01
    return path


@pytest.mark.parametrize('variant', ['tracking', 'region'])
def test_move_to_point_is_followed_in_lockstep(ros, weights, variant):
    start = tool0_position(HOME_Q)
    goal = start + np.array([0.015, -0.01, 0.01])
    gains = dict(kp_initial=10.0, kp_final=10.0) if variant == 'tracking' else \
        dict(kp_ramp_duration=1.0)
    ctrl = make_controller(ros, variant=variant, weights_file=weights, **gains)
    probe = ros.node('closed_loop_probe')
    poses, errors = Collector(), Collector()
    probe.create_subscription(PoseStamped, '/tcp_pose_broadcaster/pose', poses, 10)
    probe.create_subscription(Vector3Stamped, '/dlc_controller/tracking_error', errors, 10)
    ros.add(SimNode(context=ros.context, parameter_overrides=[
        Parameter('mode', value='lockstep'), Parameter('publish_jacobian', value=False)]))
    ros.add(TrajectoryNode(context=ros.context, parameter_overrides=[
        Parameter('kind', value='move'), Parameter('use_start_position', value=True),
        Parameter('start_position', value=start.tolist()),
        Parameter('goal', value=goal.tolist()), Parameter('move_duration', value=1.0),
        Parameter('rate', value=100.0)]))

    def sim_time():
        last = poses.last()
        return last.header.stamp.sec + last.header.stamp.nanosec * 1e-9 if last else 0.0

    wait_for(lambda: ctrl.board.counter('steps') > 0, 20.0, 'controller stepping')
    t0 = sim_time()
    wait_for(lambda: sim_time() > t0 + 1.5, 60.0, '1.5 s of simulated motion')
    x = poses.last().pose.position
    final = np.linalg.norm(np.array([x.x, x.y, x.z]) - goal)
    err = np.array([np.linalg.norm([e.vector.x, e.vector.y, e.vector.z]) for e in errors.all()])
    print(f'{variant}: |x - goal| after the move {final * 1e3:.3f} mm, max tracking error '
          f'{err.max() * 1e3:.3f} mm over {len(err)} steps')
    assert final < 1e-3  # 20 mm move ends within 1 mm of the goal
    assert err[-1] < 1e-3
    assert ctrl.board.status[0] in ('OK', 'WARN')
