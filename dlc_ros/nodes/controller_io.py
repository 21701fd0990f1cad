"""
Topics and services of the ``dlc_controller`` node (DESIGN.md section 2).

Creates the subscriptions, publishers and services for a
:class:`dlc_ros.nodes.controller_node.ControllerNode` and turns a core
``StepResult`` into the output messages; it keeps no control state.
"""

import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped, PoseStamped, Vector3Stamped
import numpy as np
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.contract import (COMMANDS, DESIRED, DIAGNOSTICS, estimated_error, JOINT_STATES,
                              LEARNING_STATE, LEARNING_STATE_STAMPED, POSE, SIM_JACOBIAN,
                              Status, TRACKING_ERROR, TRAJECTORY)
from dlc_ros.nodes.controller_markers import ControllerMarkers
from dlc_ros.recording.tap import Tap
from dlc_ros.ros import cdr
from dlc_ros.ros.qos import (incompatible_qos_callbacks, OUTPUT_QOS, SENSOR_QOS,
                             trajectory_sub_qos)
from dlc_ros.ros.topics import bytes_publisher, subscription_counter

FRAME = 'base'


class ControllerIO:
    """
    The ROS interface of the controller node.

    ``num_modules`` = n - 2 estimated-error topics (0 for the baselines);
    ``sim_jacobian``: subscribe /sim/jacobian (known_jacobian only).
    """

    def __init__(self, node, num_modules, sim_jacobian=False):
        self.node = node
        labels = node.core.learning_state_labels()
        # Per-step messages are serialized once (fixed layout: labels, names, frame) and
        # published as bytes with the stamp and values patched in (dlc_ros.ros.cdr): what
        # rclpy would send, without its per-field Python conversion.
        # learning_state: one labelled dimension per value (cv.labelled_array's layout)
        self._state_cdr = cdr.float64_multi_array(len(labels), [(str(lb), 1, 1)
                                                                for lb in labels])
        # the same values stamped and named (name[i] <-> position[i]; docs/interface.md)
        self._stamped_cdr = cdr.JointStateTemplate([str(lb) for lb in labels],
                                                   fields=('position',))
        self._cmd_cdr = cdr.float64_multi_array(len(node.joints))
        self._cmd_bytes = None      # the last command sent (re-sent by republish_command)
        self.last_command = None    # its values (tuple)
        self.last_command_wall = float('-inf')
        self._steps = 0
        self._desired_cdr = cdr.xyz_stamped(FRAME)
        self._error_cdr = cdr.xyz_stamped(FRAME)
        self._est_cdr = [cdr.xyz_stamped(FRAME) for _ in range(num_modules)]
        self._js_decoder = cdr.JointStateDecoder()
        self.cmd = node.create_publisher(Float64MultiArray, COMMANDS, OUTPUT_QOS)
        self.desired = node.create_publisher(PointStamped, DESIRED, OUTPUT_QOS)
        self.error = node.create_publisher(Vector3Stamped, TRACKING_ERROR, OUTPUT_QOS)
        self.estimated = [node.create_publisher(Vector3Stamped, estimated_error(i + 1),
                                                OUTPUT_QOS) for i in range(num_modules)]
        self.state = node.create_publisher(Float64MultiArray, LEARNING_STATE, OUTPUT_QOS)
        self.state_stamped = node.create_publisher(JointState, LEARNING_STATE_STAMPED,
                                                   OUTPUT_QOS)
        self.tap = None
        if node.p['record_tap']:  # the per-step outputs recorded in-process
            tap = self.tap = Tap(node.p['record_tap'], on_error=node.get_logger().error)
            self.cmd = tap.wrap(self.cmd, COMMANDS.msg_type, node)
            self.desired = tap.wrap(self.desired, DESIRED.msg_type, node)
            self.error = tap.wrap(self.error, TRACKING_ERROR.msg_type, node)
            self.estimated = [tap.wrap(pub, estimated_error(i + 1).msg_type, node)
                              for i, pub in enumerate(self.estimated)]
            self.state = tap.wrap(self.state, LEARNING_STATE.msg_type, node)
            self.state_stamped = tap.wrap(self.state_stamped, LEARNING_STATE_STAMPED.msg_type,
                                          node)
        # the per-step gate and write, without rclpy's Python wrapper per call
        self._write_cmd = bytes_publisher(self.cmd)
        self._outputs = [(subscription_counter(pub), bytes_publisher(pub)) for pub in (
            self.desired, self.error, self.state, self.state_stamped, *self.estimated)]
        self.markers = ControllerMarkers(node)
        self.diag = node.create_publisher(DiagnosticArray, DIAGNOSTICS, OUTPUT_QOS)
        # raw: decoded here (dlc_ros.ros.cdr), no rclpy message built per state
        self._subscribe(JointState, JOINT_STATES, self._on_joint_state_raw, SENSOR_QOS,
                        raw=True)
        self._subscribe(PoseStamped, POSE, self._on_pose_raw, SENSOR_QOS, raw=True)
        self.trajectory_qos = trajectory_sub_qos(node.p['trajectory_durability'])
        self._subscribe(MultiDOFJointTrajectory, TRAJECTORY, node.on_trajectory,
                        self.trajectory_qos)
        if sim_jacobian:
            self._subscribe(Float64MultiArray, SIM_JACOBIAN, node.on_sim_jacobian, SENSOR_QOS)
        node.create_service(Trigger, '~/save_weights', self._trigger(node.save_weights))
        node.create_service(Trigger, '~/load_weights', self._trigger(node.load_weights))
        node.create_service(Trigger, '~/reset_learning', self._trigger(node.reset_learning))
        node.create_service(SetBool, '~/pause', self._on_pause)
        node.create_service(Trigger, '~/reset', self._trigger(node.reset_hold))

    def _subscribe(self, msg_type, topic, fn, qos, raw=False):
        """Subscribe ``topic`` (remappable) with a guarded callback and QoS event handling."""
        node = self.node

        def report(policy, text, count):
            node.board.event(Status.INCOMPATIBLE_QOS, text, 'incompatible_qos')
            if count > 1:
                node.board.count('incompatible_qos', count - 1)
            node.board.put('last_incompatible_qos', f'{topic}: {policy}')
        node.create_subscription(
            msg_type, topic, self._guard(fn), qos, raw=raw,
            event_callbacks=incompatible_qos_callbacks(node, topic, qos, report))

    def _on_joint_state_raw(self, data):
        """Decode a serialized /joint_states message and hand it to the node."""
        sec, nanosec, _, names, position, velocity, _ = self._js_decoder.decode(data)
        self.node.on_joint_state_values(Time(sec=sec, nanosec=nanosec), names, position,
                                        velocity)

    def _on_pose_raw(self, data):
        """Decode a serialized pose message and hand the position to the node."""
        (sec, nanosec), _, values = cdr.pose_stamped_values(data)
        self.node.on_pose_values(Time(sec=sec, nanosec=nanosec), np.array(values[:3]))

    def _guard(self, fn):
        """Wrap a callback: an unexpected exception zeroes the command instead of the node."""
        def callback(msg):
            try:
                fn(msg)
            except Exception as exc:  # noqa: BLE001 - bad input must never end the node
                reason = f'internal error in {fn.__name__}: {type(exc).__name__}: {exc}'
                self.node.get_logger().error(reason, throttle_duration_sec=1.0)
                self.node.board.event(Status.INTERNAL_ERROR, reason, 'internal_errors')
                self.publish_command([0.0] * len(self.node.joints))
        return callback

    @staticmethod
    def _trigger(fn):
        def callback(request, response):
            response.success, response.message = fn()
            return response
        return callback

    def _on_pause(self, request, response):
        response.success, response.message = self.node.set_paused(request.data)
        return response

    def publish_command(self, cmd):
        """Publish a joint velocity command (len(joint_names),) in UR order."""
        values = tuple(np.asarray(cmd, dtype=float).tolist())
        data = self._cmd_cdr.fill(values)
        self._write_cmd(data)
        self._cmd_bytes, self.last_command = data, values
        self.last_command_wall = time.monotonic()

    def republish_command(self):
        """Publish the last command again (a state the simulator re-sent)."""
        if self._cmd_bytes is None:
            return
        self._write_cmd(self._cmd_bytes)
        self.last_command_wall = time.monotonic()

    def wait_for_command_acked(self, timeout):
        """Wait until reliable subscribers acknowledged the last command."""
        return self.cmd.wait_for_all_acked(timeout)

    def wait_for_outputs_acked(self, seconds):
        """
        Wait (at most ``seconds`` in all) until every per-step output is acknowledged.

        What a publisher's history holds when the process exits is lost: a
        recorder lagging on a loaded machine missed the last 320 commands of a
        run (issue 17).  Return True when all were acknowledged in time.
        """
        deadline = time.monotonic() + seconds
        pubs = [self.cmd, self.desired, self.error, *self.estimated, self.state,
                self.state_stamped]
        for pub in pubs:
            left = max(0.0, deadline - time.monotonic())
            if not pub.wait_for_all_acked(Duration(seconds=left)):
                return False
        return True

    def publish_step(self, stamp, cmd, x_d, res):
        """
        Publish the command, then the diagnostic topics of one successful step.

        The command goes first (the simulator waits for it); the diagnostic
        topics follow on every ``diagnostics_decimation``-th step.
        """
        self.publish_command(cmd)
        self._steps += 1
        if self._steps % self.node.p['diagnostics_decimation']:
            self.markers.on_step(stamp, None, x_d, res.jacobian, res.tracking_error)
            return
        # Each goes out only to matched subscriptions: the topics are volatile, so a
        # subscription joining later gets the next step's either way, and a DDS write
        # nobody reads costs ~5-20 us (docs/realtime.md).
        sec, nanosec = stamp.sec, stamp.nanosec
        desired, error, state, stamped, *estimated = self._outputs
        if desired[0]():
            desired[1](self._desired_cdr.fill(_floats(x_d), sec, nanosec))
        if error[0]():
            error[1](self._error_cdr.fill(_floats(res.tracking_error), sec, nanosec))
        for (count, write), tpl, err in zip(estimated, self._est_cdr, res.estimated_errors):
            if count():
                write(tpl.fill(_floats(err), sec, nanosec))
        to_state, to_stamped = state[0](), stamped[0]()
        if to_state or to_stamped:
            values = res.learning_state().tolist()
            if to_state:
                state[1](self._state_cdr.fill(values))
            if to_stamped:
                stamped[1](self._stamped_cdr.fill(sec, nanosec, values))
        self.markers.on_step(stamp, None, x_d, res.jacobian, res.tracking_error)

    def close_tap(self):
        """Finish the tap file (record_tap) after the last command."""
        if self.tap is not None:
            self.tap.close()
            self.tap = None

    def publish_diagnostics(self, msg):
        """Publish a DiagnosticArray."""
        self.diag.publish(msg)


def _floats(xyz):
    """Return the 3 values of xyz as Python floats (tolist is the fast path for arrays)."""
    if isinstance(xyz, np.ndarray):
        return xyz.tolist()
    return [float(v) for v in xyz]
