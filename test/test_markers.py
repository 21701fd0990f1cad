"""Marker builders (dlc_ros.ros.markers) and what the simulator and controller draw."""

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import MarkerArray

from dlc_ros import robots
from dlc_ros.ros import marker_cdr
from dlc_ros.ros import markers as mk
from sim_bridge.sim_markers import SimMarkers


def _rotation(quat):
    x, y, z, w = quat
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_quaternion_round_trip_on_random_rotations():
    rng = np.random.default_rng(1)
    for _ in range(200):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        if np.linalg.det(q) < 0:
            q[:, 0] = -q[:, 0]
        assert _rotation(mk.quaternion_from_matrix(q)) == pytest.approx(q, abs=1e-9)


def test_ellipsoid_is_the_image_of_the_unit_ball():
    rng = np.random.default_rng(2)
    for cols in (3, 6, 2):
        J = rng.normal(scale=0.4, size=(3, cols))
        diameters, quat = mk.ellipsoid_axes(J, scale=0.1)
        R = _rotation(quat)
        shape = R @ np.diag((diameters / 2.0) ** 2) @ R.T
        if cols >= 3:
            # {s J u : |u| <= 1} = {y : y^T (s^2 J J^T)^-1 y <= 1}
            assert shape == pytest.approx(0.01 * J @ J.T, abs=1e-12)
        else:
            assert min(diameters) == mk.MIN_AXIS  # rank 2: a flat disc
    assert mk.ellipsoid_axes(np.full((3, 3), np.nan)) is None
    bad = mk.ellipsoid('jacobian_learned', None, np.zeros(3), np.full((3, 3), np.inf))
    assert bad.action == Marker.DELETE


def test_rate_gate_passes_30_per_second_and_restarts_on_a_clock_jump():
    gate = mk.RateGate(30.0)
    passed = [t for t in range(0, 1_000_000_000, 2_000_000) if gate.due(t)]
    assert len(passed) == 30
    assert gate.due(0)  # the clock went back (a restarted simulator)
    assert not mk.RateGate(0.0).due(0)


def test_decimate_keeps_the_ends():
    pts = np.arange(3000.0 * 3).reshape(-1, 3)
    few = mk.decimate(pts, 100)
    assert len(few) <= 100 and (few[0] == pts[0]).all() and (few[-1] == pts[-1]).all()
    assert len(mk.decimate(pts[:5], 100)) == 5


def test_sim_markers_draw_the_arm_from_forward_kinematics():
    robot = robots.get('ur5e')
    draw = SimMarkers(robot, trail_length=3)
    q = robot.home + 0.1
    J = robot.position_jacobian(q)
    tip = robot.tool0_position(q)
    for i in range(5):
        msg = draw.build(None, q, tip + i * 0.01, J)
    by_ns = {m.ns: m for m in msg.markers}
    assert set(by_ns) == {'arm', 'joints', 'tool', 'trail', 'jacobian_true'}
    assert all(m.header.frame_id == 'base' for m in msg.markers)
    arm = np.array([[p.x, p.y, p.z] for p in by_ns['arm'].points])
    assert arm == pytest.approx(robot.link_frames(q)[:, :3, 3])
    assert arm[-1] == pytest.approx(tip)
    trail = [p.x for p in by_ns['trail'].points]
    assert trail == pytest.approx([tip[0] + 0.02, tip[0] + 0.03, tip[0] + 0.04])
    diameters, _ = mk.ellipsoid_axes(J[:, robot.controlled_indices()])
    ell = by_ns['jacobian_true']
    assert [ell.scale.x, ell.scale.y, ell.scale.z] == pytest.approx(diameters.tolist())
    draw.reset_trail()
    assert len(draw.trail) == 0


def _same_message(data, msg):
    """
    Tell whether ``data`` is ``msg`` serialized: same length, every field equal.

    Not the same bytes: rclpy (Fast CDR) leaves its alignment padding
    uninitialised (two serializations of one message differ there), the
    writer zeroes it.
    """
    want = serialize_message(msg)
    return len(data) == len(want) and (deserialize_message(data, type(msg))
                                       == deserialize_message(want, type(msg)))


def test_sim_markers_bytes_are_what_rclpy_serializes():
    robot = robots.get('ur5e')
    as_msg, as_bytes = SimMarkers(robot, trail_length=4), SimMarkers(robot, trail_length=4)
    rng = np.random.default_rng(3)
    for i in range(7):  # the trail fills up, then slides
        q = robot.home + rng.normal(scale=0.3, size=robot.num_joints)
        J = robot.position_jacobian(q)
        if i == 5:
            J = np.full_like(J, np.nan)  # the ellipsoid becomes a DELETE
        tip = robot.tool0_position(q)
        stamp = Time(sec=12 + i, nanosec=3_000_000 * i)
        data = as_bytes.build_bytes((stamp.sec, stamp.nanosec), q, tip, J)
        assert _same_message(data, as_msg.build(stamp, q, tip, J)), i
    msg = deserialize_message(data, MarkerArray)
    assert len(msg.markers[3].points) == 4
    assert msg.markers[4].action == Marker.ADD  # finite J again after the DELETE


def test_marker_writer_matches_every_builder():
    stamp = Time(sec=5, nanosec=7)
    pts = np.arange(12.0).reshape(4, 3) * 0.1
    J = np.array([[0.1, 0.2, 0.0], [0.0, 0.3, 0.1], [0.2, 0.0, 0.4]])
    w = marker_cdr.MarkerArrayWriter()
    w.add('arm', Marker.LINE_STRIP, (5, 7), (0.01, 0.0, 0.0), points=pts)
    w.add('joints', Marker.SPHERE_LIST, (5, 7), (0.06,) * 3, points=pts[:1])
    w.add('tool', Marker.SPHERE, (5, 7), (0.02,) * 3, position=(0.1, -0.2, 0.3))
    w.add('trail', Marker.LINE_STRIP, (5, 7), (0.003, 0.0, 0.0), points=np.zeros((0, 3)))
    w.ellipsoid('jacobian_learned', (5, 7), (0.4, 0.5, 0.6), J)
    w.add('desired_path', Marker.SPHERE, (5, 7), action=Marker.DELETE)
    want = mk.array([mk.line_strip('arm', stamp, pts, 0.01),
                     mk.sphere_list('joints', stamp, pts[:1], 0.06),
                     mk.sphere('tool', stamp, (0.1, -0.2, 0.3), 0.02),
                     mk.line_strip('trail', stamp, (), 0.003),
                     mk.ellipsoid('jacobian_learned', stamp, (0.4, 0.5, 0.6), J),
                     mk.delete('desired_path', stamp)])
    assert _same_message(w.bytes(), want)
    assert _same_message(marker_cdr.MarkerArrayWriter().bytes(), MarkerArray())


class _FakeNode:
    def __init__(self):
        self.published = []

    def create_publisher(self, kind, topic, qos):
        node = self

        class Pub:
            def publish(self, msg):
                node.published.append(msg)

            def get_subscription_count(self):
                return 1  # a viewer is subscribed
        return Pub()


def test_controller_markers_delete_the_path_when_the_trajectory_is_dropped():
    from dlc_ros.nodes.controller_markers import ControllerMarkers
    node = _FakeNode()
    draw = ControllerMarkers(node)
    path = np.arange(15.0).reshape(5, 3)
    draw.set_path(path)
    draw.on_step(Time(sec=1), np.ones(3), np.zeros(3), np.eye(3))
    # the per-step markers go out serialized: what rclpy sends for the same messages
    path_msg, step_msg = node.published
    assert _same_message(path_msg, mk.array([mk.line_strip('desired_path', Time(sec=1), path,
                                                           0.002)]))
    assert _same_message(step_msg, mk.array([
        mk.sphere('desired', Time(sec=1), np.zeros(3), 0.015),
        mk.ellipsoid('jacobian_learned', Time(sec=1), np.ones(3), np.eye(3))]))
    node.published.clear()
    draw.on_step(Time(sec=2, nanosec=4), np.ones(3), np.zeros(3), np.eye(3))
    restamped = deserialize_message(node.published[0], MarkerArray)  # the path, re-stamped
    assert restamped.markers[0].ns == 'desired_path'
    assert restamped.markers[0].header.stamp == Time(sec=2, nanosec=4)
    node.published.clear()
    draw.sync(True, Time(sec=2))
    assert not node.published
    draw.sync(False, Time(sec=2))
    (deleted,) = node.published
    assert {(m.ns, m.action) for m in deleted.markers} == {
        ('desired_path', Marker.DELETE), ('desired', Marker.DELETE),
        ('jacobian_learned', Marker.DELETE)}
    draw.sync(False, Time(sec=3))
    assert len(node.published) == 1  # deleted once
