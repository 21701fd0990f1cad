"""Trajectory node over real topics: message contents, matching, latching, ~/start, kinds."""

import time

from harness import Collector, wait_for
import numpy as np
import pytest
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.nodes.trajectory_node import build_plan, SPECS, TrajectoryNode
from dlc_ros.ros import conversions as cv
from dlc_ros.ros.qos import TRAJECTORY_SUB_QOS, trajectory_sub_qos
from dlc_ros.trajectory import shapes
from dlc_ros.trajectory.validation import validate_trajectory


def _node(ros, **params):
    return ros.add(TrajectoryNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))


def _listen(ros, name='traj_listener', qos=TRAJECTORY_SUB_QOS):
    got = Collector()
    ros.node(name).create_subscription(MultiDOFJointTrajectory, '/dlc_controller/trajectory',
                                       got, qos)
    return got


@pytest.mark.ros
def test_lemniscate_message_waits_for_a_volatile_subscriber_and_is_valid(ros):
    node = _node(ros, laps=2, period=10.0, rate=50.0)
    time.sleep(0.3)
    assert node.published == 0  # nobody subscribed yet: a volatile subscriber would miss it
    got = _listen(ros)  # the controller's default QoS (RELIABLE + VOLATILE)
    msg = wait_for(got.last, 10.0, 'trajectory published after the match')
    assert node.published == 1
    arr = cv.trajectory_arrays(msg)
    assert validate_trajectory(**arr.validation_args()) == (True, '')
    assert msg.header.frame_id == 'base' and list(msg.joint_names) == ['tool0']
    assert arr.stamp == 0.0
    assert node.last_shape_start == pytest.approx(5.0)  # approach_duration
    np.testing.assert_allclose(arr.positions[0], shapes.PAPER_INITIAL_POSITION, atol=1e-12)
    i0 = int(round(5.0 * 50))
    np.testing.assert_allclose(arr.positions[i0], shapes.lemniscate_start(), atol=1e-12)
    np.testing.assert_allclose(arr.positions[-1], shapes.lemniscate_start(), atol=1e-12)
    assert arr.times[-1] == pytest.approx(25.0)
    assert arr.velocities is not None and np.all(np.isfinite(arr.velocities))


@pytest.mark.ros
def test_latched_for_a_transient_local_subscriber(ros):
    node = _node(ros, rate=20.0)
    first = _listen(ros, 'first_listener')
    wait_for(first.last, 10.0, 'first delivery')
    assert node.published == 1
    # a transient-local subscriber (trajectory_durability option) started later gets it too
    late = _listen(ros, 'late_listener', trajectory_sub_qos('transient_local'))
    msg = wait_for(late.last, 10.0, 'latched trajectory')
    assert len(cv.trajectory_arrays(msg).times) == len(cv.trajectory_arrays(first.last()).times)
    assert node.published == 1


@pytest.mark.ros
def test_start_service_republishes_with_new_parameters(ros):
    node = _node(ros, publish_on_start=False, kind='circle', rate=20.0)
    got = _listen(ros)
    probe = ros.node('traj_probe')
    client = probe.create_client(Trigger, '/dlc_trajectory/start')
    assert client.wait_for_service(timeout_sec=10.0)
    assert len(got) == 0
    fut = client.call_async(Trigger.Request())
    wait_for(fut.done, 10.0, 'start response')
    assert fut.result().success, fut.result().message
    msg = wait_for(got.last, 10.0, 'circle')
    arr = cv.trajectory_arrays(msg)
    centre = np.array(node.get_parameter('circle_centre').value)
    np.testing.assert_allclose(np.linalg.norm(arr.positions - centre, axis=1), 0.05, atol=1e-12)
    bad = node.set_parameters([Parameter('kind', value='spiral')])[0]
    assert not bad.successful and 'kind' in bad.reason
    assert not node.set_parameters([Parameter('rate', value=-1.0)])[0].successful


def _defaults(**changes):
    p = {s.name: s.default for s in SPECS}
    p.update(changes)
    return p


def test_build_plan_kinds():
    t, p, v, s0 = build_plan(_defaults(kind='move'))
    assert len(t) == 1 and v is None and t[0] == 5.0  # controller starts from where it is
    t, p, v, s0 = build_plan(_defaults(kind='move', use_start_position=True))
    np.testing.assert_allclose(p[0], shapes.PAPER_HOME_POSITION)
    t, p, v, s0 = build_plan(_defaults(use_start_position=True))
    assert s0 == pytest.approx(10.0)  # start -> initial (5 s) -> c + r1 (5 s)
    np.testing.assert_allclose(p[0], shapes.PAPER_HOME_POSITION)
    t, p, v, s0 = build_plan(_defaults(use_approach=False))
    assert s0 == 0.0
    np.testing.assert_allclose(p[0], shapes.lemniscate_start())
    with pytest.raises(ValueError):
        build_plan(_defaults(kind='circle', circle_normal=(0.0, 0.0, 0.0)))
    with pytest.raises(ValueError):
        build_plan(_defaults(goal=(0.0, float('nan'), 0.0), kind='move'))
