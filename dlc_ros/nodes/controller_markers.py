"""
What the controller draws on ``/dlc_controller/markers`` (MarkerArray, frame ``base``).

At MARKER_RATE (Hz of the step stamps, the controller's clock): the desired
point and the ellipsoid of the learned J_hat at the measured tool position
(same scale as the simulator's true-J ellipsoid, dlc_ros.ros.markers).  The
desired path of the active trajectory (at most PATH_POINTS points) when a
trajectory is accepted and then once per PATH_PERIOD s, so a viewer joining
or seeking in a recording finds it; deleted (with x_d and the ellipsoid)
when the controller drops its trajectory, so nothing shows a path that is
no longer followed.  The per-step markers go out serialized
(dlc_ros.ros.marker_cdr: no rclpy message per Point), the path serialized
once per trajectory and re-stamped in place.
"""

import struct

import numpy as np
from visualization_msgs.msg import MarkerArray

from dlc_ros.contract import CONTROLLER_MARKERS
from dlc_ros.ros import marker_cdr
from dlc_ros.ros import markers as mk
from dlc_ros.ros.qos import COMMAND_QOS
from dlc_ros.ros.topics import subscription_counter

TOPIC = CONTROLLER_MARKERS
PATH_POINTS = 1000
PATH_PERIOD = 1.0  # s
PATH_WIDTH = 0.002  # m
DESIRED_DIAMETER = 0.015  # m
#: where the first marker's header stamp sits in a serialized MarkerArray (encapsulation,
#: marker count)
_FIRST_STAMP = 8
_STAMP = struct.Struct('<iI')


class ControllerMarkers:
    """Publisher of the controller's markers (see module docstring)."""

    def __init__(self, node):
        self.pub = node.create_publisher(MarkerArray, TOPIC, COMMAND_QOS)
        self._subscribers = subscription_counter(self.pub)
        self._gate = mk.RateGate(mk.MARKER_RATE)
        self._path_gate = mk.RateGate(1.0 / PATH_PERIOD)
        self._path = None
        self._path_msg = None

    def set_path(self, positions):
        """Take the positions (N, 3) of a newly accepted trajectory; drawn at the next step."""
        self._path = mk.decimate(positions, PATH_POINTS)
        self._path_msg = None  # built at the first step, then re-stamped (1000 Points)
        self._path_gate = mk.RateGate(1.0 / PATH_PERIOD)

    def sync(self, trajectory_active, stamp):
        """Delete the drawn path, x_d and J_hat once no trajectory is active (called at ~2 Hz)."""
        if trajectory_active or self._path is None:
            return
        self._path = None
        self.pub.publish(mk.array([mk.delete(ns, stamp) for ns in
                                   ('desired_path', 'desired', 'jacobian_learned')]))

    def on_step(self, stamp, x, x_d, jacobian, tracking_error=None):
        """
        Publish what is due at step ``stamp``: x, x_d (3,) m, J_hat (3, m).

        ``x`` None: x = x_d + tracking_error, computed only when a marker is due.
        """
        t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        if not self._subscribers():
            return  # nobody draws them (volatile: a viewer joining gets the next ones)
        sec_nsec = (stamp.sec, stamp.nanosec)
        if self._path is not None and self._path_gate.due(t_ns):
            if self._path_msg is None:
                path = marker_cdr.MarkerArrayWriter()
                path.add('desired_path', mk.Marker.LINE_STRIP, sec_nsec,
                         (PATH_WIDTH, 0.0, 0.0), points=self._path)
                self._path_msg = bytearray(path.bytes())
            _STAMP.pack_into(self._path_msg, _FIRST_STAMP, *sec_nsec)
            self.pub.publish(bytes(self._path_msg))
        if self._gate.due(t_ns):
            if x is None:
                x = np.add(x_d, tracking_error)
            out = marker_cdr.MarkerArrayWriter()
            out.add('desired', mk.Marker.SPHERE, sec_nsec, (DESIRED_DIAMETER,) * 3,
                    position=x_d)
            out.ellipsoid('jacobian_learned', sec_nsec, x, jacobian)
            self.pub.publish(out.bytes())
