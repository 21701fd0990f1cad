"""
Safety actions of the ``dlc_controller`` node: drop and hold, admission, ``~/reset``.

A mixin of :class:`dlc_ros.nodes.controller_node.ControllerNode` (it uses the
node's ``p``, ``tracker``, ``board``, ``core``, ``io``, ``_lock`` and the step
bookkeeping ``_primed``, ``_pending_js``, ``_pose``, ``_last_t``).  The rules
are in :mod:`dlc_ros.nodes.motion_hold` (when to drop and hold) and
:mod:`dlc_ros.trajectory.validation` (what a trajectory may ask).
"""

import time

from dlc_ros.contract import Status
from dlc_ros.nodes.motion_hold import Hold, JointContinuity
from dlc_ros.robots.limits import limits_of
from dlc_ros.trajectory.validation import motion_problem, MotionLimits, stamp_problem


class SafetyActions:
    """Drop-and-hold on discontinuities, trajectory admission and ``~/reset``."""

    def _init_safety(self):
        self.robot = limits_of(self.p['robot'])
        self.hold = Hold()
        self.continuity = JointContinuity(self.robot.speed_limit(self.controlled),
                                          self.p['position_jump_tolerance'])
        self._watchdog_reason = None
        self._watchdog_pending = {}
        self._watchdog_pose_t = None

    def _watchdog_hold(self, reason):
        """
        Handle a watchdog timeout (``reason``): the verdict waits for the inputs.

        When the joint states and the pose come back, a clock that moved on
        by more than ``dt_max`` across the gap (the robot went on without the
        controller) drops a started trajectory; otherwise (a stalled machine
        or lockstep simulator) it goes on.
        """
        if self.tracker.started and self._watchdog_reason is None:
            self._watchdog_reason = reason
            self._watchdog_pending = {'joint state': True, 'pose': self._pose is not None}
            self._watchdog_pose_t = self._pose[1] if self._pose is not None else None

    def _after_watchdog(self, stream, t_prev, t):
        """Give the verdict of one input stream (``stream``) after a watchdog timeout."""
        reason = self._watchdog_reason
        if reason is None or not self._watchdog_pending.get(stream):
            return
        if t_prev is not None and t - t_prev > self.p['dt_max']:
            self._watchdog_reason = None
            self._drop_trajectory(f'{reason} (watchdog); the {stream} clock moved on '
                                  f'{t - t_prev:.3f} s meanwhile', started_only=True)
            return
        self._watchdog_pending[stream] = False
        if not any(self._watchdog_pending.values()):
            self._watchdog_reason = None

    def _pose_after_watchdog(self, t):
        """Verdict of the pose stream after a watchdog timeout (pose stamp t, s)."""
        self._after_watchdog('pose', self._watchdog_pose_t, t)

    # ------------------------------------------------------------ drop, hold
    def _drop_trajectory(self, reason, started_only=False):
        """
        Drop the active and pending trajectories (if any) and reset the step chain.

        ``started_only`` (the watchdog): only if one has taken over already; a
        trajectory received while the inputs were stale (a controller started
        before the simulator) still starts when they come.
        """
        self._primed = False
        self._pending_js = None
        if not self.tracker.active or (started_only and not self.tracker.started):
            return
        self.tracker.clear()
        text = self.hold.drop(reason)
        self.get_logger().warning(text, throttle_duration_sec=1.0)
        self.board.event(Status.TRAJECTORY_DROPPED, text, 'dropped_trajectories')
        self.board.put('last_dropped_trajectory', reason)

    def _discontinuous(self, t, q):
        """
        Return True (zeros published) if the joint state breaks the motion.

        A clock that jumped backwards or a joint that jumped drops the
        trajectory; the dt chain restarts on this state, and a pose stamped
        after it (the old clock) is forgotten.
        """
        self.continuity.tolerance = self.p['position_jump_tolerance']
        t_prev = self.continuity.last_time
        problem = self.continuity.check(t, q, self.controlled)
        if not problem:
            self._after_watchdog('joint state', t_prev, t)
            return False
        self._watchdog_reason = None
        self._drop_trajectory(problem)
        self.board.event(Status.INPUT_DISCONTINUITY, problem, 'input_discontinuities')
        self._last_t = t
        if self._pose is not None and self._pose[1] > t:
            self._pose = None
        self._older_poses.clear()
        self._zero_out(*self.hold.idle_status())
        return True

    def _idle(self):
        """Zero command with the idle or holding status."""
        self._primed = False
        self._zero_out(*self.hold.idle_status())

    # -------------------------------------------------------------- admission
    def motion_limits(self):
        """Return the MotionLimits in effect (parameters and robot description)."""
        radius = self.robot.reach_radius if self.p['check_reach'] else float('inf')
        return MotionLimits(tuple(self.robot.reach_centre), radius,
                            self.p['max_trajectory_speed'],
                            self.p['max_trajectory_acceleration'],
                            self.p['max_start_delay'], self.p['max_start_age'])

    def _check_against_arm(self, trajectory, stamp, t):
        """Return why a trajectory taking over at time t is refused, or ''."""
        limits = self.motion_limits()
        return stamp_problem(stamp, t, limits, time.time()) or motion_problem(trajectory, limits)

    def _admit(self, arr):
        """
        Submit a message-valid trajectory; return the refusal reason or ''.

        Checked now against the latest joint-state time and pose; before the
        first of them, when it would take over (reported then).
        """
        with self._lock:
            if self._last_t is None or self._pose is None:
                self.tracker.submit(arr.times, arr.positions, arr.velocities, arr.stamp,
                                    check=self._check_against_arm)
                self.hold.accepted()
                return ''
            t = self._last_t
            preview = self.tracker.preview(arr.times, arr.positions, arr.velocities, t,
                                           self._pose[0])
            reason = self._check_against_arm(preview, arr.stamp, t)
            if reason:
                return reason
            self.tracker.submit(arr.times, arr.positions, arr.velocities, arr.stamp)
            self.hold.accepted()
            return ''

    def _refuse(self, reason):
        """Log (WARN) and report a refused trajectory; the current motion is kept."""
        self.get_logger().warning(f'trajectory rejected: {reason}; keeping current motion',
                                  throttle_duration_sec=1.0)
        self.board.event(Status.REJECTED_TRAJECTORY, f'trajectory rejected: {reason}',
                         'rejected_trajectories')
        self.board.put('last_rejected_trajectory', reason)

    def _report_refusals(self):
        """Report refusals of deferred checks (trajectories received before any state)."""
        while self.tracker.refusals:
            self._refuse(self.tracker.refusals.pop(0))

    # ------------------------------------------------------------------ reset
    def reset_hold(self):
        """
        ``~/reset``: clear a latched fault, drop the trajectory, hold; return (ok, message).

        The weights are kept (nothing is reloaded); observers restart at the
        next step; a new trajectory is accepted afterwards as usual.  Pause
        is not changed.
        """
        with self._lock:
            latched = getattr(self.core, 'fault', '')
            if hasattr(self.core, 'clear_fault'):
                self.core.clear_fault()
            had = self.tracker.active
            self.tracker.clear()
            self.hold.reset()
            self._primed = False
            self._pending_js = None
            self.io.publish_command(self._zero)
            self.board.set(*self.hold.idle_status())
            self.board.count('resets')
        parts = [f'cleared latched fault ({latched})' if latched else 'no latched fault',
                 'trajectory dropped' if had else 'no trajectory',
                 'holding the measured position, weights kept']
        if self.paused:
            parts.append('still paused (~/pause false to resume)')
        text = 'reset: ' + '; '.join(parts)
        self.get_logger().info(text)
        return True, text
