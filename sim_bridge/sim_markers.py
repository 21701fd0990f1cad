"""
What the simulator draws on ``/sim/markers`` (visualization_msgs/MarkerArray, frame ``base``).

The arm's links from forward kinematics of the robot description (the DH
frames base, 1..n, tool0 as a line strip with a sphere per joint), the exact
tool tip, its trail (the last ``trail_length`` tip positions, one per
marker publication) and the ellipsoid of the true Jacobian of the default
controlled joints (the one the controller's learned J_hat is compared with,
dlc_ros.ros.markers).  No rclpy: the node publishes :meth:`SimMarkers.build_bytes`,
the same MarkerArray as :meth:`SimMarkers.build` serialized directly
(dlc_ros.ros.marker_cdr: 1.4 ms of rclpy message building and conversion
per publication otherwise).
"""

from collections import deque

import numpy as np

from dlc_ros.ros import marker_cdr
from dlc_ros.ros import markers as mk

LINK_WIDTH = 0.035  # m
JOINT_DIAMETER = 0.06  # m
TOOL_DIAMETER = 0.02  # m
TRAIL_WIDTH = 0.003  # m


class SimMarkers:
    """MarkerArray of the arm, tool trail and true-Jacobian ellipsoid."""

    def __init__(self, robot, trail_length=150):
        self.robot = robot
        self.columns = robot.controlled_indices()
        self.trail = deque(maxlen=max(int(trail_length), 1))
        # the trail's Point messages, kept: one new Point per publication instead of
        # rebuilding all of them (150 rclpy Points were most of a 1.4 ms build)
        self._trail_points = deque(maxlen=self.trail.maxlen)

    def reset_trail(self):
        """Forget the trail (the arm was put back, e.g. ~/reset)."""
        self.trail.clear()
        self._trail_points.clear()

    def _advance(self, q, tip, jacobian):
        """Add ``tip`` to the trail; return (link origins (n + 2, 3), tip (3,), J columns)."""
        origins = self.robot.link_frames(q)[:, :3, 3]
        tip = np.asarray(tip, dtype=float)
        self.trail.append(tip.copy())
        self._trail_points.append(mk.point(tip))
        return origins, tip, np.asarray(jacobian, dtype=float)[:, self.columns]

    def build_bytes(self, stamp, q, tip, jacobian):
        """Return :meth:`build`'s MarkerArray serialized (bytes); ``stamp`` (sec, nanosec)."""
        origins, tip, J = self._advance(q, tip, jacobian)
        out = marker_cdr.MarkerArrayWriter()
        out.add('arm', mk.Marker.LINE_STRIP, stamp, (LINK_WIDTH, 0.0, 0.0), points=origins)
        out.add('joints', mk.Marker.SPHERE_LIST, stamp, (JOINT_DIAMETER,) * 3,
                points=origins[:-1])
        out.add('tool', mk.Marker.SPHERE, stamp, (TOOL_DIAMETER,) * 3, position=tip)
        out.add('trail', mk.Marker.LINE_STRIP, stamp, (TRAIL_WIDTH, 0.0, 0.0),
                points=np.array(self.trail))
        out.ellipsoid('jacobian_true', stamp, tip, J)
        return out.bytes()

    def build(self, stamp, q, tip, jacobian):
        """Return the MarkerArray for joint positions q (n,), tip (3,) and J (3, n)."""
        origins, tip, J = self._advance(q, tip, jacobian)
        trail = mk.line_strip('trail', stamp, (), TRAIL_WIDTH)
        trail.points = list(self._trail_points)
        return mk.array([
            mk.line_strip('arm', stamp, origins, LINK_WIDTH),
            mk.sphere_list('joints', stamp, origins[:-1], JOINT_DIAMETER),
            mk.sphere('tool', stamp, tip, TOOL_DIAMETER),
            trail,
            mk.ellipsoid('jacobian_true', stamp, tip, J),
        ])
