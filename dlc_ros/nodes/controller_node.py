"""
Deep-Jacobian learning controller node (executable ``controller``), DESIGN.md sections 2 and 4.

Thin rclpy wrapper around ``dlc_ros.core.controller.DeepJacobianController``
(Matsuno and Cheah: observers eq1/eq1a, update laws eq9-eq261, control laws
eq16/eq16a) or, by ``controller_type``, one of the issue-8 baselines
(``dlc_ros.nodes.controller_choice``: known_jacobian alone subscribes
``/sim/jacobian``; a service a baseline cannot serve answers success=False).

Each new ``/joint_states`` message (with the pose of the same stamp when
``sync_pose``) is one control step with dt = stamp difference (with
``pose_matching``: one step per new pose, on the joint state of its stamp,
the command held in between; dlc_ros.core.pose_matching); the
desired x_d, xdot_d come from the active ``/dlc_controller/trajectory`` and
the k_p ramp clock t is the time since that trajectory started.  All outputs
carry the joint state's stamp.

Zero velocity is commanded (never a stale value) when: no trajectory yet
(OK, idle), paused, a controlled joint is missing (ERROR), any input or result
is non-finite (ERROR), dt is outside [dt_min, dt_max] (WARN), the pose is
missing or older than ``pose_max_age`` (WARN), the watchdog sees no joint
state / pose within its timeout (WARN), and at shutdown.  A state whose pose
was lost while a later state's pose already arrived (a burst) steps on the
newest pose not after it, or is skipped (counted ``skipped_states``): never
on a pose measured after the state.  Rejected
trajectories (``dlc_ros.trajectory.validation``) are logged, counted on
``/diagnostics`` (WARN for one report) and the current motion is kept.

Services (std_srvs): ``~/save_weights`` (Trigger, to ``autosave_path``),
``~/load_weights`` (Trigger, from ``weights_file``), ``~/reset_learning``
(Trigger: reload ``weights_file`` or re-initialise; observers reset; clears a
latched core fault), ``~/pause`` (SetBool: true = zero commands and learning
frozen, false = resume with observers reset).
"""

import argparse
import collections
import math
import sys
import threading
import time

import numpy as np
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dlc_ros.cli import parse
from dlc_ros.contract import Level, Status
from dlc_ros.core.pipeline import LEARNING
from dlc_ros.core.pose_matching import PoseMatcher
from dlc_ros.nodes import controller_choice as choice
from dlc_ros.nodes.controller_io import ControllerIO
from dlc_ros.nodes.controller_safety import SafetyActions
from dlc_ros.nodes.controller_services import WeightsServices
from dlc_ros.ros import controller_params as cp
from dlc_ros.ros import conversions as cv
from dlc_ros.ros import parameters
from dlc_ros.ros.diagnostics import resolve, StatusBoard, unit_key
from dlc_ros.ros.executors import add_executor_argument, make_executor
from dlc_ros.ros.spin import freeze_heap, run_node, StopOnSignal
from dlc_ros.trajectory.tracker import DesiredTracker, HOLDING
from dlc_ros.trajectory.validation import validate_trajectory


#: poses kept besides the latest one (a burst of states can be overtaken by this many)
OLDER_POSES = 16


class ControllerNode(SafetyActions, WeightsServices, Node):
    """The ``dlc_controller`` node (see module docstring)."""

    def __init__(self, node_name='dlc_controller', *, context=None, parameter_overrides=None,
                 **kwargs):
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides,
                         **kwargs)
        self.p = parameters.declare(self, cp.ALL_SPECS)
        reason = cp.check_node_values(self.p)
        if reason:
            raise ValueError(reason)
        self.config = cp.config_from_values(self.p)
        self.joints = list(self.p['joint_names'])
        self.controlled = list(self.p['controlled_joints'])
        self._cmd_index = [self.joints.index(j) for j in self.controlled]
        self._joints = cv.JointSelector(self.controlled)
        self.kind = self.p['controller_type']
        self.core, self.sim_jacobian, self._seed = choice.build_controller(
            self.kind, self.config, self.joints, self.controlled, self.p['weights_file'],
            self.p['robot'], self.p['pose_noise_std'])
        # a controller without the learning capability (frozen network) never learns
        self._can_learn = LEARNING in self.core.capabilities
        self._lock = threading.RLock()
        title = 'deep Jacobian' if self.kind == 'deep' else f'{self.kind} baseline'
        self.board = StatusBoard(f'{self.get_name()}: {title} controller',
                                 self.p['hardware_id'])
        self.board.set(Status.WAITING_FOR_JOINT_STATES)
        self.tracker = DesiredTracker()
        self._init_safety()
        self.paused = False
        self._primed = False
        self._last_t = None
        self._stamp = None
        self._pose = None
        # the poses before the latest one (a state overtaken by a later pose steps on them)
        self._older_poses = collections.deque(maxlen=OLDER_POSES)
        self._pending_js = None
        self.matcher = (PoseMatcher(max_gap=self.p['dt_max']) if self.p['pose_matching']
                        else None)
        now = time.monotonic()
        self._last_js_wall = self._last_pose_wall = now
        self._zero = np.zeros(len(self.joints))
        self.last_result = None
        self._last_good = None
        self.add_on_set_parameters_callback(parameters.vetting_callback(
            lambda changes: cp.check_change(self.p, changes)))
        self.add_post_set_parameters_callback(self._apply_parameters)
        self.io = ControllerIO(self, self.core.num_modules,
                               self.sim_jacobian is not None)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / self.p['watchdog_rate'], self._watchdog, clock=steady)
        self.create_timer(1.0 / self.p['publish_diagnostics_rate'], self._publish_diagnostics,
                          clock=steady)
        self.create_timer(self.p['autosave_period'], self._autosave, clock=steady)
        self.get_logger().info(
            f'{self.kind} ({self.config.variant}) controller on {self.controlled}, hidden '
            f'{self.config.hidden_sizes}, weights '
            f'{self.p["weights_file"] or "random (seed %d)" % self.config.init_seed}; core '
            f'step {self.core.core_kernel} ({self.core.core_kernel_note})')

    # ------------------------------------------------------------ parameters
    def _apply_parameters(self, params):
        with self._lock:
            for prm in params:
                self.p[prm.name] = parameters.plain_value(prm.value)
            self.config = cp.config_from_values(self.p)
            self.core.set_config(self.config)
            self.core.learning_enabled = self.learning_flag()

    def learning_flag(self):
        """Return whether the core may learn now (config, pause, frozen type)."""
        return self._can_learn and self.config.learning_enabled and not self.paused

    # ---------------------------------------------------------------- inputs
    def on_pose(self, msg):
        """Store the measured tool0 position of a PoseStamped; step a state waiting for it."""
        self.on_pose_values(msg.header.stamp, cv.pose_position(msg))

    def on_pose_values(self, stamp, x):
        """Store the measured tool0 position x (3,) m of stamp (Time) (see on_pose)."""
        if not np.isfinite(x).all():
            reason = f'non-finite pose {x.tolist()} dropped'
            self.get_logger().error(f'{reason}: zero velocity commanded',
                                    throttle_duration_sec=1.0)
            # an event, not the status: the steps on the last valid pose set that (OK, or
            # WARN once it is older than pose_max_age), which /diagnostics must keep showing
            self.board.event(Status.REJECTED_POSE, reason, 'rejected_poses')
            with self._lock:
                pending, self._pending_js = self._pending_js, None
                if pending is not None:
                    # answer the state waiting for this pose once, on the last valid
                    # pose (zeros + WARN once that is older than pose_max_age): a
                    # second answer would advance a lockstep simulator twice
                    self._control(*pending)
                    return
            self.io.publish_command(self._zero)
            return
        with self._lock:
            t_pose = cv.stamp_to_sec(stamp)
            self._last_pose_wall = time.monotonic()
            self._pose_after_watchdog(t_pose)
            if self.matcher is not None:  # used at the next joint state
                self.matcher.add_pose(t_pose, x)
                return
            if self._pose is not None:
                self._older_poses.append(self._pose)
            self._pose = (x, t_pose)
            pending = self._pending_js
            if pending is not None and self._pose[1] >= pending[0]:
                self._pending_js = None
                self._control(*pending)

    def on_joint_state(self, msg):
        """Gate a JointState (names, finiteness, dt) and step the core on it."""
        self.on_joint_state_values(msg.header.stamp, msg.name, msg.position, msg.velocity)

    def on_joint_state_values(self, stamp, names, position, velocity):
        """Gate a joint state given as stamp (Time), names and sequences (see on_joint_state)."""
        with self._lock:
            self._last_js_wall = time.monotonic()
            self._stamp = stamp
            q, qdot, reason = self._joints.select(names, position, velocity)
            if reason:
                return self._fault(Status.REJECTED_JOINT_STATE, reason, 'rejected_joint_states')
            if not (np.isfinite(q).all() and np.isfinite(qdot).all()):
                return self._fault(Status.REJECTED_JOINT_STATE,
                                   'non-finite joint position or velocity',
                                   'rejected_joint_states')
            t = cv.stamp_to_sec(stamp)
            if self._discontinuous(t, q):
                return  # clock backwards or a joint jump: trajectory dropped, holding
            first = self._last_t is None
            dt = math.inf if first else t - self._last_t
            if not first and dt == 0.0:
                return self._repeated_state()
            if not first and dt < self.p['dt_min']:
                return self._fault(Status.DT_TOO_SMALL,
                                   f'dt = {dt:.3g} s < dt_min = {self.p["dt_min"]} '
                                   '(stamp repeated or backwards)', 'rejected_dt')
            if self._pending_js is not None:
                # the pose for the previous state never came: step it with the latest one
                pending, self._pending_js = self._pending_js, None
                self._control(*pending)
            self._last_t = t
            if first:
                self._primed = False
                return self._zero_out(Status.FIRST_JOINT_STATE)
            if dt > self.p['dt_max']:
                self._primed = False
                return self._fault(Status.DT_TOO_LARGE,
                                   f'dt = {dt:.3g} s > dt_max = {self.p["dt_max"]}: '
                                   'step skipped, observers reset', 'rejected_dt')
            if self.matcher is not None:
                return self._control_matched(t, stamp, q, qdot, dt)
            if self.p['sync_pose'] and (self._pose is None or self._pose[1] < t):
                self._pending_js = (t, stamp, q, qdot, dt)
                return
            self._control(t, stamp, q, qdot, dt)

    def on_sim_jacobian(self, msg):
        """Store the simulator's true Jacobian (known_jacobian only)."""
        with self._lock:
            reason = self.sim_jacobian.update(msg.data)
        if reason:
            self.get_logger().error(f'{reason}: message dropped', throttle_duration_sec=1.0)
            self.board.event(Status.REJECTED_JACOBIAN, reason, 'rejected_jacobians')

    def on_trajectory(self, msg):
        """Validate a desired trajectory (DESIGN.md 2.1); accept it or keep the current one."""
        arr = cv.trajectory_arrays(msg)
        ok, reason = validate_trajectory(**arr.validation_args())
        reason = self._admit(arr) if ok else reason
        if reason:
            return self._refuse(reason)
        with self._lock:
            self.io.markers.set_path(arr.positions)
        self.board.count('accepted_trajectories')
        self.get_logger().info(f'trajectory accepted: {len(arr.times)} points, '
                               f'{arr.times[-1]:.3f} s')
        freeze_heap(collect=False)  # what the trajectory keeps: out of the collector's way

    # ------------------------------------------------------------------ step
    def _control_matched(self, t, stamp, q, qdot, dt):
        """pose_matching: step on a pose matched by stamp, else hold the last command."""
        m = self.matcher.add_joint_state(t, q, qdot)
        if m is None:
            return self._control(t, stamp, q, qdot, dt, hold=True)
        self._pose = (m.x, m.t)
        if m.dt is None:
            self._primed = False  # a new chain: observers restart at this measurement
        return self._control(t, stamp, m.q, m.qdot, m.dt or dt, t_error=m.t)

    def _control(self, t, stamp, q, qdot, dt, hold=False, t_error=None):
        """
        Run one core step at joint-state time t (s) and publish the results.

        pose_matching: ``t_error`` is the pose's stamp (x_d is taken there,
        xdot_d and the ramp at t); ``hold`` re-sends the last command once
        every check passed (no new pose to step on).
        """
        if self._pose is None:
            return self._zero_out(Status.NO_POSE)
        x, t_pose = self._pose
        if t_pose > t and self.matcher is None:
            # a later state's pose overtook this state (its own pose was lost in a burst):
            # step on the newest pose not after it, or skip it (a newer state is here)
            older = next((p for p in reversed(self._older_poses) if p[1] <= t), None)
            if older is None:
                self.board.count('skipped_states')
                return
            x, t_pose = older
        age = t - t_pose
        if age > self.p['pose_max_age']:
            self._primed = False
            return self._zero_out(Status.STALE_POSE,
                                  f'pose is {age:.3g} s older than the joint state '
                                  f'(pose_max_age = {self.p["pose_max_age"]})')
        if self.paused:
            self._primed = False
            return self._zero_out(Status.PAUSED)
        desired = self.tracker.sample(t, x)
        self._report_refusals()
        if desired is None:
            return self._idle()
        x_d, xdot_d, t_traj, phase = desired
        if t_error is not None:
            x_d = self.tracker.sample(t_error, x)[0]
        if self.sim_jacobian is not None and not self.sim_jacobian.ready:
            self.get_logger().warning('known_jacobian: no /sim/jacobian received yet: zero '
                                      'velocity commanded', throttle_duration_sec=1.0)
            return self._zero_out(Status.NO_SIM_JACOBIAN)
        if self._seed is not None:
            choice.seed_estimate(self.core, self._seed, q)
            self._seed = None
        if hold:
            if not self._primed:
                return self._zero_out(Status.WAITING_FOR_POSE)
            self.io.republish_command()
            return
        if not self._primed:
            self.core.reset(x)
            self._primed = True
        res = self.core.step(q, qdot, x, x_d, xdot_d, dt, max(t_traj, 0.0))
        self.last_result = res
        if not res.ok or not np.isfinite(res.qdot).all():
            reason = res.reason if not res.ok else 'non-finite command from the core'
            self.get_logger().error(f'control step failed: {reason}',
                                    throttle_duration_sec=1.0)
            self.board.count('failed_steps')
            return self._zero_out(Status.STEP_FAILED, reason)
        cmd = self._zero.copy()
        cmd[self._cmd_index] = res.qdot
        self.io.publish_step(stamp, cmd, x_d, res)
        self.board.count('steps')
        self._last_good = res       # its figures go on /diagnostics at the diagnostics rate
        text = 'holding final position' if phase == HOLDING else phase
        reason = res.reason  # computed when read (the compiled step's result)
        self.board.set(res.status, f'{text}: {reason}' if reason else text)

    # --------------------------------------------------------------- helpers
    def _zero_out(self, status, reason=None):
        """Publish a zero command and set the status."""
        self.io.publish_command(self._zero)
        self.board.set(status, reason)

    def _fault(self, status, reason, counter):
        """Zero command, status, counted event and a throttled log for a rejected input."""
        # one call site per severity: rclpy refuses a throttled site changing severity
        if resolve(status)[0] == Level.ERROR:
            self.get_logger().error(f'{reason}: zero velocity commanded',
                                    throttle_duration_sec=1.0)
        else:
            self.get_logger().warning(f'{reason}: zero velocity commanded',
                                      throttle_duration_sec=1.0)
        self.board.event(status, reason, counter)
        self._zero_out(status, reason)

    def _repeated_state(self):
        """
        Handle a joint state that repeats the last stamp (it was answered already).

        A lockstep simulator re-sends a state only when no command reached it
        for a while: then the last command (computed for this very state) is
        sent again.  Any faster repeat (a burst, a duplicated message) gets no
        answer: a second one would make a lockstep simulator advance twice and
        leave every later command one period late.
        """
        if time.monotonic() - self.io.last_command_wall >= self.p['repeat_answer_gap']:
            self.io.republish_command()
            self.board.count('reanswered_states')
            return
        reason = 'repeated joint state stamp (dt = 0 < dt_min): ignored, last command stands'
        self.get_logger().warning(reason, throttle_duration_sec=1.0)
        self.board.event(Status.DT_TOO_SMALL, reason, 'rejected_dt')

    def _watchdog(self):
        now = time.monotonic()
        with self._lock:
            if self._stamp is None:
                # nothing received yet: this node never commanded motion, and a zero sent
                # into the start of a lockstep simulator would step it out of turn
                return
            js_age, pose_age = now - self._last_js_wall, now - self._last_pose_wall
            if js_age > self.p['joint_state_timeout']:
                reason = f'no joint state for {js_age:.2f} s'
            elif pose_age > self.p['pose_timeout']:
                reason = f'no pose for {pose_age:.2f} s'
            else:
                return
            # a started trajectory never resumes after the robot went on without us
            self._watchdog_hold(reason)
            # the source may come back with a new clock (restarted simulator): the next
            # state starts a fresh dt chain (not refused as 'backwards'), with a new pose
            self._last_t = None
            self._pending_js = self._pose = None
            self._older_poses.clear()
            if self.matcher is not None:
                self.matcher.reset()
            self.board.count('watchdog_zeros')
            self._zero_out(Status.INPUT_TIMEOUT, f'{reason}: zero velocity (watchdog)')

    def _publish_diagnostics(self):
        stamp = self._stamp if self._stamp is not None else self.get_clock().now().to_msg()
        self.board.put('paused', self.paused)
        self.board.put('trajectory_active', self.tracker.active)
        tap = self.io.tap
        if tap is not None and tap.failed:
            self.board.put('record_tap', tap.failed)
        res = self._last_good
        if res is not None:
            self.board.put(unit_key('kp', '1/s'), f'{res.kp:.4g}')
            self.board.put('cond', f'{res.cond:.4g}')
            self.board.put(unit_key('tracking_error_norm', 'm'),
                           f'{np.linalg.norm(res.tracking_error):.4g}')
        self.io.publish_diagnostics(self.board.render(stamp))
        self.io.markers.sync(self.tracker.active, stamp)

    def _autosave(self):
        if self.p['autosave_path']:
            ok, text = self.save_weights()
            if not ok:
                self.get_logger().error(text, throttle_duration_sec=10.0)

    def stop(self):
        """Publish a zero command (and autosave) before the node goes away."""
        try:
            self.io.publish_command(self._zero)
            # every output acknowledged (a lagging recorder loses what is left unsent)
            self.io.wait_for_outputs_acked(5.0)
        except Exception as exc:  # noqa: BLE001 - the context may already be gone
            print(f'dlc_controller: could not publish the zero command at shutdown: {exc}',
                  file=sys.stderr)
        if self.p['autosave_path']:
            self.save_weights()
        self.io.close_tap()

    def destroy_node(self):
        """Command zero velocity, then destroy the node."""
        self.stop()
        return super().destroy_node()


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros controller``."""
    parser = argparse.ArgumentParser(
        prog='controller',
        description='Deep-Jacobian learning controller (Matsuno and Cheah). Parameters via '
                    '--ros-args --params-file config/region.yaml (node dlc_controller).')
    add_executor_argument(parser)
    args, ros_args = parse(parser, argv)
    # Own signal handling: the context must still be valid to publish zeros on exit.
    rclpy.init(args=['controller', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    # A flag, not an exception: a KeyboardInterrupt raised inside an rclpy call
    # can surface as an unrelated error; installed also when SIGINT was ignored.
    stop = StopOnSignal()
    # any exception in start-up is a configuration error: it ends the process (2)
    return run_node('controller', ControllerNode, make_executor(args.executor), stop=stop,
                    refused=(Exception,))


if __name__ == '__main__':
    sys.exit(main())
