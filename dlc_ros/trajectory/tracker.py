"""
Which desired trajectory is active, and where it is at a given time.

Node-free bookkeeping of DESIGN.md section 2.1, as ros2_control's
JointTrajectoryController does it: a newly accepted trajectory replaces the
current one at the next control step; ``header.stamp`` zero means "start at
that step", otherwise the stamp is the start time (same clock as the joint
state stamps).  If its first point has ``time_from_start`` > 0 it is reached
smoothly from where the desired position is now (the current trajectory's
sample, or the measured position when none is active).  After the last point
the final position is held.

A trajectory may carry a ``check(trajectory, stamp, t)`` (reach, implied
speed, stamp against the clock, :mod:`dlc_ros.trajectory.validation`) to run
when it would take over, for trajectories received before the controller
knew its clock and position; a refusal keeps the current motion and is kept
in :attr:`DesiredTracker.refusals` for the node to report.
"""

from dlc_ros.trajectory.sampler import PiecewiseTrajectory

IDLE, WAITING, TRACKING, HOLDING = 'idle', 'waiting for start', 'tracking', 'holding final'


class DesiredTracker:
    """Holds the active and the pending trajectory; samples x_d(t), xdot_d(t)."""

    def __init__(self):
        self._current = None
        self._start = 0.0
        self._pending = None
        self.generation = 0
        self.refusals = []

    @property
    def active(self):
        """Return True once a trajectory has been activated (or is pending)."""
        return self._current is not None or self._pending is not None

    @property
    def started(self):
        """Return True once a trajectory has taken over (it may be waiting or holding)."""
        return self._current is not None

    def submit(self, times, positions, velocities=None, stamp=0.0, check=None):
        """
        Queue a validated trajectory; it takes over at the next :meth:`sample`.

        times (K,) s from start, positions (K, 3) m, velocities (K, 3) m/s or
        None, stamp (s) start time, 0 = start at the next sample; ``check``
        see the module docstring (None: already checked).
        """
        self._pending = (times, positions, velocities, float(stamp), check)

    def preview(self, times, positions, velocities, t, x_measured):
        """Return the PiecewiseTrajectory a submission would become if it took over at t."""
        start_pos, start_vel = self._start_state(t, x_measured)
        return PiecewiseTrajectory(times, positions, velocities, start_pos, start_vel)

    def _start_state(self, t, x_measured):
        if self._current is not None:
            return self._current.sample(t - self._start)
        return x_measured, None

    def clear(self):
        """Drop every trajectory (back to idle)."""
        self._current = self._pending = None

    def sample(self, t, x_measured):
        """
        Return (x_d (3,), xdot_d (3,), t_traj, phase) at time ``t``, or None if idle.

        ``t_traj`` is the time since the active trajectory started (the k_p
        ramp clock), ``phase`` one of WAITING, TRACKING, HOLDING.
        """
        if self._pending is not None:
            self._activate(t, x_measured)
        if self._current is None:
            return None
        t_traj = t - self._start
        x_d, xdot_d = self._current.sample(t_traj)
        if t_traj < 0.0:
            phase = WAITING
        elif t_traj >= self._current.duration:
            phase = HOLDING
        else:
            phase = TRACKING
        return x_d, xdot_d, t_traj, phase

    def _activate(self, t, x_measured):
        times, positions, velocities, stamp, check = self._pending
        self._pending = None
        start = t if stamp == 0.0 else stamp
        # the prefix point (where the desired position is now) sits at the new time 0
        trajectory = self.preview(times, positions, velocities, t, x_measured)
        reason = check(trajectory, stamp, t) if check is not None else ''
        if reason:
            self.refusals.append(reason)
            return
        self._current = trajectory
        self._start = start
        self.generation += 1
