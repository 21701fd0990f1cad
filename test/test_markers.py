"""Marker builders (dlc_ros.ros.markers) and what the simulator and controller draw."""

import numpy as np
import pytest
from visualization_msgs.msg import Marker

from dlc_ros import robots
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
    from builtin_interfaces.msg import Time
    from dlc_ros.nodes.controller_markers import ControllerMarkers
    node = _FakeNode()
    draw = ControllerMarkers(node)
    draw.set_path(np.zeros((5, 3)))
    draw.on_step(Time(sec=1), np.zeros(3), np.zeros(3), np.eye(3))
    assert {m.ns for a in node.published for m in a.markers} == {
        'desired_path', 'desired', 'jacobian_learned'}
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
