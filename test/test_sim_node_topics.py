"""The sim node over real topics: contract types, frames, names (DESIGN.md section 2)."""

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from harness import Collector, wait_for
import numpy as np
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from sim_bridge.sim_node import SimNode
from dlc_ros.robots.ur5e import HOME_Q, JOINT_NAMES, tool0_position

TOPICS = {
    '/joint_states': JointState,
    '/tcp_pose_broadcaster/pose': PoseStamped,
    '/clock': Clock,
    '/sim/jacobian': Float64MultiArray,
    '/diagnostics': DiagnosticArray,
}


def _subscribe(probe, best_effort=True):
    got = {}
    for topic, kind in TOPICS.items():
        got[topic] = Collector()
        qos = qos_profile_sensor_data if best_effort else 10
        probe.create_subscription(kind, topic, got[topic], qos)
    return got


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_realtime_topics_carry_contract(ros):
    """Every topic arrives with its type, frame, names and sim-time stamps."""
    probe = ros.node('probe')
    got = _subscribe(probe)  # sensor-data QoS, as the controller subscribes
    ros.add(SimNode(context=ros.context, parameter_overrides=[
        Parameter('mode', value='realtime'), Parameter('diagnostics_period', value=0.1)]))
    wait_for(lambda: all(len(c) > 2 for c in got.values()), 15.0, 'all sim topics')
    js = got['/joint_states'].last()
    assert tuple(js.name) == JOINT_NAMES
    assert len(js.position) == len(js.velocity) == len(js.effort) == 6
    np.testing.assert_allclose(js.position, HOME_Q, atol=1e-3)  # at rest at home
    pose = got['/tcp_pose_broadcaster/pose'].last()
    assert pose.header.frame_id == 'base'
    p = pose.pose.position
    np.testing.assert_allclose([p.x, p.y, p.z], tool0_position(HOME_Q), atol=1e-3)
    o = pose.pose.orientation
    assert math.isclose(o.x ** 2 + o.y ** 2 + o.z ** 2 + o.w ** 2, 1.0, rel_tol=1e-9)
    jac = got['/sim/jacobian'].last()
    assert [(d.label, d.size) for d in jac.layout.dim] == [('rows', 3), ('cols', 6)]
    assert len(jac.data) == 18
    clock = got['/clock'].last().clock
    assert clock.sec + clock.nanosec * 1e-9 > 0.0
    diag = got['/diagnostics'].last()
    status = diag.status[0]
    assert status.name == 'sim: ur5e' and status.message
    # OK, or WARN only for realtime overruns on a loaded machine (timing, not logic).
    assert status.level == DiagnosticStatus.OK or 'overrun' in status.message, status.message
    # Stamps are simulated time: multiples of the 2 ms period, increasing.
    stamps = [_stamp(m) for m in got['/joint_states'].all()]
    assert all(b > a for a, b in zip(stamps, stamps[1:]))
    assert all(abs(s / 0.002 - round(s / 0.002)) < 1e-6 for s in stamps)


def test_lockstep_markers_at_30_hz_of_sim_time_from_forward_kinematics(ros):
    from sim_support import LockstepDriver, lockstep_node, stamp_ns
    from visualization_msgs.msg import MarkerArray
    from dlc_ros import robots
    driver = LockstepDriver(ros)
    drawn = Collector()
    driver.probe.create_subscription(MarkerArray, '/sim/markers', drawn, 100)
    lockstep_node(ros)
    wait_for(lambda: driver.probe.count_publishers('/sim/markers'), 10.0, 'marker publisher')
    cmd = [0.2, -0.1, 0.1, 0.0, 0.0, 0.0]
    states = driver.run([cmd] * 250)  # 0.5 s of simulated time
    wait_for(lambda: any(stamp_ns(m.markers[0]) >= 483_000_000 for m in drawn.all()), 10.0,
             'the markers of the last steps')
    arrays = drawn.all()
    stamps = sorted({stamp_ns(a.markers[0]) for a in arrays})
    assert len(stamps) == 16  # 0 .. 0.5 s every 1/30 s (34 ms on the 2 ms grid)
    last = arrays[-1]
    by_ns = {m.ns: m for m in last.markers}
    q = next(np.array(s.position) for s in states if stamp_ns(s) == stamp_ns(last.markers[0]))
    arm = np.array([[p.x, p.y, p.z] for p in by_ns['arm'].points])
    np.testing.assert_allclose(arm, robots.get('ur5e').link_frames(q)[:, :3, 3], atol=1e-9)
    assert len(by_ns['trail'].points) == 16
    assert by_ns['jacobian_true'].header.frame_id == 'base'
