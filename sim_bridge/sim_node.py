"""
MuJoCo arm simulator node (executable ``sim``), DESIGN.md sections 2 and 3.

The arm is the robot description named by the ``robot`` parameter
(dlc_ros.robots; default ``ur5e``, 6 joints).  Publishes ``/joint_states``,
``/clock``, ``/sim/jacobian`` (3 x n, evaluation only) every control period,
``/sim/markers`` (arm, tool trail, true-Jacobian ellipsoid at ``marker_rate``,
:mod:`sim_bridge.sim_markers`),
``/tcp_pose_broadcaster/pose`` (frame ``base``) as the sensor model releases
it (default every period, stamped like the joint state; see
:mod:`sim_bridge.sensor_model` for pose_rate, pose_latency, tool_offset,
noise) and ``/diagnostics`` every ``diagnostics_period``; subscribes
``/forward_velocity_controller/commands`` (n joint velocities, the arm's
joint order).
All stamps are simulated time (step count x period) whatever
``use_sim_time`` says, so the node is its own time source.

Modes:

* ``realtime``: a wall-clock timer steps and publishes at ``publish_rate``;
  late ticks are caught up (at most 5 periods at once, then the schedule is
  re-based and diagnostics WARN).
* ``lockstep``: after each publish the node waits for a command; the command
  callback itself steps one period and publishes (no timer in the loop).  An
  invalid command still advances, holding the previous command, as time does
  on the robot.  With no command for ``lockstep_timeout`` s of wall time the
  node advances anyway (diagnostics WARN), except before the first command
  (``lockstep_wait_for_first_command``), when it re-publishes the initial
  state every 0.1 s so a late controller finds it.  Same commands in, same states out.
  With ``lockstep_start_subscribers`` = N > 0 the initial state is published
  only once the state topics have N matched subscriptions and the command
  topic a matched publisher; commands before that are ignored, and the state
  is re-sent only after ``lockstep_timeout``; with ``lockstep_end_time`` > 0
  the node stops advancing there, after waiting (at most 5 s) until the
  reliable readers acknowledged every state (issue 17: a deterministic start
  and end, nothing lost by a lagging recorder when the node exits).

The command subscription is reliable in lockstep and best effort in realtime
(:func:`command_qos`: a reliable reader holds every newer command back until
a lost one is repaired; the newest command is the one that counts).
Commands follow forward_velocity_controller: a message with the wrong
length or a non-finite value is dropped whole (throttled WARN log and
/diagnostics) and the last valid command is held; values beyond the joint
speed limits (UR5e: pi rad/s) are clamped by the core, counted
(``clamped_commands``) and reported as a WARN on /diagnostics naming the
largest request and its joint.  With ``command_timeout_enabled`` (the
default, as the UR driver does) the velocity is zeroed when no valid command
arrived for ``command_timeout`` s of simulated time after a first one (WARN
while it lasts).
Service ``~/reset`` (std_srvs/Trigger) puts the arm back at
``initial_positions`` at rest, keeping the clock running.
"""

import argparse
import copy
import sys
import time

import numpy as np
import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.qos import ReliabilityPolicy
from rcl_interfaces.msg import SetParametersResult
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from dlc_ros import contract
from dlc_ros.cli import parse
from dlc_ros.recording.tap import Tap
from dlc_ros.ros import markers as mk
from dlc_ros.ros.diagnostics import unit_key
from dlc_ros.ros import topics
from dlc_ros.ros.executors import add_executor_argument, make_executor
from dlc_ros.ros.spin import run_node
from sim_bridge import sensor_model
from sim_bridge import sim_messages as sm
from sim_bridge.sim_core import ArmSim
from sim_bridge.sim_markers import SimMarkers
from sim_bridge.sim_params import check, sensor_settings
from sim_bridge.sim_ros_params import declare_all

COMMAND_TOPIC = contract.COMMANDS
MAX_CATCH_UP = 5
REPUBLISH_PERIOD = 0.1  # s, initial state re-sent until a controller answers
END_ACK_TIMEOUT = 5.0  # s, lockstep end: wait for the readers to acknowledge the states


class SimNode(Node):
    """ROS 2 front end of :class:`sim_bridge.sim_core.ArmSim`."""

    def __init__(self, node_name='sim', *, context=None, parameter_overrides=None,
                 **kwargs):
        super().__init__(node_name, context=context,
                         parameter_overrides=parameter_overrides, **kwargs)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.p = declare_all(self)
        self._period_ns = int(round(1e9 / self.p['publish_rate']))
        self.sim = ArmSim(self.p['initial_positions'], self._period_ns * 1e-9,
                          self.p['physics_timestep'], seed=self.p['seed'],
                          robot=self.p['robot'], **sensor_settings(self.p))
        self._zero = np.zeros(self.sim.num_joints)
        self._drop_rng = np.random.default_rng(self.p['seed'] + 1)
        self.lockstep = self.p['mode'] == 'lockstep'
        self._group = MutuallyExclusiveCallbackGroup()
        # Every output reliable (contract QoS 'command'): a reliable publisher
        # also serves the controller's best-effort sensor subscriptions.
        self._pub_js = topics.publisher(self, contract.JOINT_STATES)
        self._pub_pose = topics.publisher(self, contract.POSE)
        self._pub_clock = topics.publisher(self, contract.CLOCK)
        self._pub_jac = topics.publisher(self, contract.SIM_JACOBIAN)
        self._tap = None
        if self.p['record_tap']:  # the per-period topics recorded in-process; the tap
            # counts as one subscription of each (lockstep_start_subscribers included)
            self._tap = Tap(self.p['record_tap'], on_error=self.get_logger().error)
            self._pub_js, self._pub_pose, self._pub_clock, self._pub_jac = (
                self._tap.wrap(pub, topic.msg_type, self) for pub, topic in (
                    (self._pub_js, contract.JOINT_STATES), (self._pub_pose, contract.POSE),
                    (self._pub_clock, contract.CLOCK),
                    (self._pub_jac, contract.SIM_JACOBIAN)))
        self._pub_diag = topics.publisher(self, contract.DIAGNOSTICS)
        self._pub_markers = topics.publisher(self, contract.SIM_MARKERS)
        # the per-period gates and writes, without rclpy's Python wrapper per call
        self._out = {name: (topics.subscription_counter(pub), topics.bytes_publisher(pub))
                     for name, pub in (('js', self._pub_js), ('pose', self._pub_pose),
                                       ('clock', self._pub_clock), ('jac', self._pub_jac),
                                       ('markers', self._pub_markers))}
        self._markers = SimMarkers(self.sim.robot, self.p['marker_trail_length'])
        self._marker_gate = mk.RateGate(self.p['marker_rate'])
        self._msgs = sm.StateMessages(self.sim.joint_names)
        self._counts = dict(commands=0, dropped=0, lockstep_timeouts=0, overruns=0,
                            pose_dropped=0, command_timeouts=0, clamped_commands=0)
        self._window = dict(self._counts)
        self._last_drop_reason = ''
        self._last_clamp = ''
        self._got_command = False
        self._last_command_step = 0
        self._timed_out = False
        # raw: decoded by sim_messages.parse_command (no rclpy message per command)
        self._sub_cmd = self.create_subscription(Float64MultiArray, COMMAND_TOPIC,
                                                 self._on_command, command_qos(self.lockstep),
                                                 callback_group=self._group, raw=True)
        self.create_service(Trigger, '~/reset', self._on_reset, callback_group=self._group)
        self._diag_wall = (time.monotonic(), 0)
        self.create_timer(self.p['diagnostics_period'], self._publish_diagnostics,
                          callback_group=self._group)
        # lockstep with lockstep_start_subscribers: the first state waits for the matches
        self._started = not (self.lockstep and self.p['lockstep_start_subscribers'] > 0)
        if self._started:
            self._publish_state()
        if self.lockstep:
            tick = min(self.p['lockstep_timeout'] / 2.0, REPUBLISH_PERIOD / 2.0)
            self.create_timer(tick, self._on_lockstep_watchdog, callback_group=self._group)
        else:
            self._rt_origin = None  # set at the first tick: spinning may start later
            self.create_timer(self._period_ns * 1e-9, self._on_realtime_tick,
                              callback_group=self._group)
        self.get_logger().info(
            f'{self.p["robot"]} simulator in {self.p["mode"]} mode at '
            f'{self.p["publish_rate"]:g} Hz, '
            f'{self.sim.substeps} physics substeps per period')

    # ------------------------------------------------------------ parameters
    def _on_set_parameters(self, params):
        for param in params:
            reason = check(param.name, param.value, self._robot_name())
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        if hasattr(self, 'sim'):
            new = dict(self.p, **{p.name: p.value for p in params})
            reason = sensor_model.check_settings(sensor_settings(new), self.sim.control_period)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            self._apply_runtime(params)
        return SetParametersResult(successful=True)

    def _robot_name(self):
        """Return the ``robot`` parameter (declared first; read-only)."""
        if self.has_parameter('robot'):
            return self.get_parameter('robot').value
        return None

    def _apply_runtime(self, params):
        """Take parameter changes that are allowed while running into effect."""
        for param in params:
            value = param.value
            listed = param.name in ('initial_positions', 'tool_offset')
            self.p[param.name] = [float(v) for v in value] if listed else value
        changed = {p.name for p in params} & set(sensor_model.DEFAULTS)
        if changed:
            self.sim.set_sensor(**{k: v for k, v in sensor_settings(self.p).items()
                                   if k in changed})

    # -------------------------------------------------------------- commands
    def _on_command(self, data):
        """Take a serialized command (bytes, or a Float64MultiArray from a test)."""
        if not self._started or self._finished():
            return  # not an answer to any state of ours (a watchdog zero, a stray publisher)
        if isinstance(data, Float64MultiArray):
            data = serialize_message(data)
        cmd, reason = sm.parse_command(data, self.sim.num_joints)
        if cmd is None:
            self._counts['dropped'] += 1
            self._last_drop_reason = reason
            # WARN like its /diagnostics entry (the arm holds the last valid command)
            self.get_logger().warning(f'dropped command on {COMMAND_TOPIC}: {reason}; '
                                      'holding the last valid command',
                                      throttle_duration_sec=1.0)
        else:
            applied = self.sim.set_velocity_command(cmd)
            if applied.tolist() != cmd:  # cmd: the parsed list (finite values)
                self._note_clamp(cmd)
            self._counts['commands'] += 1
            self._got_command = True
            self._last_command_step = self.sim.step_count
            self._timed_out = False
        if self.lockstep:
            self._advance()

    def _note_clamp(self, cmd):
        """Count a command beyond the joint speed limit and remember the worst joint."""
        self._counts['clamped_commands'] += 1
        limits = np.asarray(self.sim.robot.velocity_limits, dtype=float)
        i = int(np.argmax(np.abs(np.asarray(cmd, dtype=float)) / limits))
        limit = limits[i]
        self._last_clamp = (f'{cmd[i]:.3g} rad/s on {self.sim.joint_names[i]}, limit '
                            f'{limit:.4g} rad/s')
        self.get_logger().warning(f'command clamped to the joint speed limit: '
                                  f'{self._last_clamp}', throttle_duration_sec=1.0)

    def _on_lockstep_watchdog(self):
        if not self._started:
            self._started = self._subscribers_matched()
            if self._started:
                self._publish_state()
            return
        if self._finished():
            return
        idle = time.monotonic() - self._last_publish_wall
        if not self._got_command and self.p['lockstep_wait_for_first_command']:
            # matched readers got the state (reliable): a re-send would only repeat it
            gated = self.p['lockstep_start_subscribers'] > 0
            if idle >= (self.p['lockstep_timeout'] if gated
                        else min(self.p['lockstep_timeout'], REPUBLISH_PERIOD)):
                self._publish_state()
            return
        if idle < self.p['lockstep_timeout']:
            return
        self._counts['lockstep_timeouts'] += 1
        self._advance()

    def _finished(self):
        end = self.p['lockstep_end_time']
        return (self.lockstep and end > 0.0
                and self.sim.step_count * self._period_ns >= round(end * 1e9))

    def _subscribers_matched(self):
        want = self.p['lockstep_start_subscribers']
        return (self._pub_js.get_subscription_count() >= want
                and self._pub_pose.get_subscription_count() >= want
                and self._sub_cmd.get_publisher_count() >= 1)

    def _on_realtime_tick(self):
        period = self._period_ns * 1e-9
        # The grid's period boundaries lie half a period before the ticks: a tick a little
        # earlier than the first one (it came late) is still its own period.  With the
        # boundaries on the ticks, every tick a few us less late than the first one stepped
        # nothing and the next one two periods with one state: 440-450 states/s at 500 Hz
        # (docs/realtime.md).
        if self._rt_origin is None:
            self._rt_origin = (time.monotonic() - 1.5 * period, self.sim.step_count)
        wall0, step0 = self._rt_origin
        due = int((time.monotonic() - wall0) / period) + step0
        n = due - self.sim.step_count
        if n > MAX_CATCH_UP:
            self._counts['overruns'] += 1
            self._rt_origin = (time.monotonic() - 0.5 * period, self.sim.step_count + 1)
            n = 1
        for _ in range(n):
            self._advance(publish=False)
        if n > 0:
            self._publish_state()

    def _advance(self, publish=True):
        """Step one control period (command timeout applied) and publish."""
        # after a first command only: before it the arm is at rest, nothing to time out
        if self.p['command_timeout_enabled'] and self._got_command and not self._timed_out:
            idle = (self.sim.step_count - self._last_command_step) * self._period_ns * 1e-9
            if idle >= self.p['command_timeout']:
                self.sim.set_velocity_command(self._zero)
                self._counts['command_timeouts'] += 1
                self._timed_out = True
        self.sim.step()
        if not np.isfinite(self.sim.data.qpos).all():
            self.get_logger().error('physics diverged (non-finite state); resetting')
            self.sim.reset()
        if publish:
            self._publish_state()
        if self._finished():
            self._end_of_run()

    def _end_of_run(self):
        """
        lockstep_end_time reached: wait (at most 5 s) until every state is acknowledged.

        What a publisher's history holds when the process exits is lost, and
        the session stops this node soon after the end: a recorder lagging on
        a loaded machine would miss the last states (issue 17).  Acknowledged
        means in the reader's queue; the recorder drains that at its stop.
        """
        deadline = time.monotonic() + END_ACK_TIMEOUT
        for pub in (self._pub_js, self._pub_pose, self._pub_clock, self._pub_jac):
            left = max(0.0, deadline - time.monotonic())
            if not pub.wait_for_all_acked(Duration(seconds=left)):
                self.get_logger().warning(
                    f'lockstep end: {pub.topic_name} not acknowledged by every reader '
                    f'within {END_ACK_TIMEOUT:g} s')
                return

    def destroy_node(self):
        """Finish the tap file (record_tap), then destroy the node."""
        if self._tap is not None:
            self._tap.close()
            self._tap = None
        return super().destroy_node()

    def _on_reset(self, request, response):
        self.sim.initial_positions = np.asarray(self.p['initial_positions'], dtype=float)
        steps = self.sim.step_count
        self.sim.reset(step_count=steps)  # time never runs backwards on /clock
        self._markers.reset_trail()
        self._last_command_step = steps
        self._publish_state()
        response.success, response.message = True, 'reset to initial_positions at rest'
        return response

    # ------------------------------------------------------------ publishing
    def _publish_state(self):
        # A per-period message goes out only to matched subscriptions: every output is
        # volatile, so a subscription joining later gets the next period's either way,
        # and an unread DDS write costs as much as the rest of the period's Python.
        # The controller's inputs (pose, Jacobian, joint state) go first and the rest
        # (/clock, markers) after: with a recorder every write to it costs this process
        # ~40-80 us, which then overlaps with the controller's step instead of delaying it.
        sim, msgs, out = self.sim, self._msgs, self._out
        t_ns = sim.step_count * self._period_ns
        last = self.p['joint_state_last']
        if not last:
            self._publish_joint_state(t_ns)
        drop = self.p['pose_drop_probability']
        for sample in sim.pose_samples:  # none, one or (latency just lowered) several
            if drop > 0.0 and self._drop_rng.random() < drop:
                self._counts['pose_dropped'] += 1
                continue
            count, write = out['pose']
            if count():
                write(msgs.fill_pose(sample.stamp_step * self._period_ns, sample.position,
                                     sample.quaternion))
        count, write = out['jac']
        if self.p['publish_jacobian'] and count():
            write(msgs.fill_jacobian(sim.jacobian()))
        if last:    # the controller steps on the joint state: the rest of the step is there
            self._publish_joint_state(t_ns)
        count, write = out['clock']
        if count():
            write(msgs.fill_clock(t_ns))
        count, write = out['markers']
        if self._marker_gate.due(t_ns) and count():
            write(self._markers.build_bytes(sm.split_ns(t_ns), sim.q, sim.true_point_position,
                                            sim.jacobian()))
        self._last_publish_wall = time.monotonic()

    def _publish_joint_state(self, t_ns):
        sim = self.sim
        count, write = self._out['js']
        if count():
            write(self._msgs.fill_joint_state(t_ns, sim.measured_q, sim.qdot, sim.effort))

    def _publish_diagnostics(self):
        now, steps = time.monotonic(), self.sim.step_count
        wall0, steps0 = self._diag_wall
        rtf = (steps - steps0) * self._period_ns * 1e-9 / max(now - wall0, 1e-9)
        self._diag_wall = (now, steps)
        new = {k: v - self._window[k] for k, v in self._counts.items()}
        self._window = dict(self._counts)
        code, message = status_of(new, self._last_drop_reason, self._timed_out,
                                  self._last_clamp)
        values = {'mode': self.p['mode'], unit_key('sim_time', 's'): f'{self.sim.time:.6f}',
                  'real_time_factor': f'{rtf:.3f}', **self._counts,
                  unit_key('command', 'rad/s'): np.array2string(self.sim.command, precision=4)}
        self._pub_diag.publish(sm.diagnostics(
            sm.stamp(steps * self._period_ns), f'sim: {self.p["robot"]}', code, message,
            values, f'mujoco_{self.p["robot"]}'))


def command_qos(lockstep):
    """
    Return the command subscription's QoS: reliable in lockstep, best effort in realtime.

    In lockstep every command is a step: a lost one would stall the loop.
    In realtime the newest command is the only one that matters, and a
    reliable reader delivers in order: over a link that lost a command
    (a partition, a flapping link) every newer command waited for its
    repair, which takes until the writer's next heartbeat; the arm stood
    still for 2.2 s after a 0.3 s outage and 7 s after 20 flaps while the
    controller commanded (issue 17, faults N4 and N5).  Best effort matches
    reliable and best-effort publishers alike.
    """
    qos = copy.copy(topics.profile(COMMAND_TOPIC.sub_qos))
    if not lockstep:
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    return qos


def status_of(new, drop_reason, timed_out, clamp=''):
    """Return (contract Status code, message) for the counts ``new`` of the last window."""
    reasons = []
    if new['dropped']:
        reasons.append(f'{new["dropped"]} invalid command(s) dropped ({drop_reason})')
    if new.get('clamped_commands'):
        reasons.append(f'{new["clamped_commands"]} command(s) clamped to the joint speed '
                       f'limit (last: {clamp})')
    if new['lockstep_timeouts']:
        reasons.append(f'{new["lockstep_timeouts"]} lockstep command timeout(s)')
    if timed_out:
        reasons.append('command timeout: velocity zeroed')
    if new['overruns']:
        reasons.append(f'{new["overruns"]} realtime overrun(s)')
    if reasons:
        return contract.Status.SIM_WARNING, '; '.join(reasons)
    return contract.Status.SIM_RUNNING, contract.Status.SIM_RUNNING.text


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros sim``."""
    parser = argparse.ArgumentParser(
        prog='sim', description='MuJoCo arm simulator node (parameters via --ros-args; '
        'robot:=<name> picks the arm)')
    add_executor_argument(parser)
    args, ros_args = parse(parser, argv)
    rclpy.init(args=['sim', *ros_args])
    return run_node('sim: invalid parameter', SimNode, make_executor(args.executor),
                    refused=(InvalidParameterTypeException, InvalidParameterValueException,
                             ValueError))


if __name__ == '__main__':
    sys.exit(main())
