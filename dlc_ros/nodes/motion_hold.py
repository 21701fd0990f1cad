"""
No motion nobody asked for: when the controller drops its trajectory and holds.

Plain Python (no rclpy), used by :class:`dlc_ros.nodes.controller_node.ControllerNode`.
The trajectory is dropped, and zero joint velocity commanded (the drives
hold the measured position), when the measurements show that the robot or
its clock is no longer the one the trajectory was planned for:

* the joint-state clock jumps backwards (a restarted simulator or driver,
  a replayed bag): the dt chain restarts on the new clock;
* a controlled joint moved farther between two states than its speed limit
  allows (``|dq| > v_max dt + position_jump_tolerance``): the robot was reset
  (``/sim/reset``) or moved by something else;
* the watchdog saw no joint state or pose for its timeout while a trajectory
  had taken over, and the input comes back with its clock moved on by more
  than ``dt_max`` across the gap (the robot went on without the controller:
  a broken link, a killed simulator; a restarted clock counts as jumping
  backwards).  If the clocks did not move on, the robot's world stood still
  too (an overloaded machine, a lockstep simulator waiting for an answer)
  and the trajectory goes on.  A trajectory received while the inputs were
  stale (e.g. before the simulator started) is kept and starts when they
  come;
* ``~/reset`` (the documented recovery, see
  :mod:`dlc_ros.nodes.controller_services`).

A dropped trajectory never resumes by itself; only a new trajectory that is
accepted afterwards moves the arm.  While holding after a drop the status is
WARN and names the cause; after ``~/reset`` it is OK.
"""

import numpy as np

from dlc_ros.contract import Status

#: Status while idle before any trajectory arrived.
IDLE = (Status.IDLE, Status.IDLE.text)


class JointContinuity:
    """
    Detect a joint-state stream that cannot be the same motion.

    ``speed_limits`` (m,) rad/s of the controlled joints; ``tolerance`` rad
    added to ``speed_limits * dt`` (measurement noise, stamp jitter).
    """

    def __init__(self, speed_limits, tolerance):
        self.speed_limits = np.asarray(speed_limits, dtype=float)
        self.tolerance = float(tolerance)
        self._last = None

    @property
    def last_time(self):
        """Return the stamp (s) of the last state checked, or None."""
        return None if self._last is None else self._last[0]

    def forget(self):
        """Start afresh: the next state is compared with nothing."""
        self._last = None

    def check(self, t, q, joint_names=None):
        """
        Return why the state (t s, q (m,) rad) breaks the motion, or ''.

        The state becomes the reference of the next check either way.
        """
        last, self._last = self._last, (t, np.array(q, dtype=float))
        if last is None:
            return ''
        t0, q0 = last
        dt = t - t0
        if dt < 0.0:
            return (f'joint-state clock jumped backwards by {-dt:.6g} s '
                    f'(from {t0:.6f} s to {t:.6f} s)')
        moved = np.abs(self._last[1] - q0)
        allowed = self.speed_limits * dt + self.tolerance
        bad = np.flatnonzero(moved > allowed)
        if bad.size:
            i = int(bad[np.argmax(moved[bad] - allowed[bad])])
            name = joint_names[i] if joint_names is not None else f'joint {i}'
            return (f'{name} jumped {moved[i]:.4g} rad in {dt:.4g} s (at most '
                    f'{allowed[i]:.4g} rad at its speed limit): robot reset or moved')
        return ''


class Hold:
    """Why the controller holds; the idle status it reports."""

    def __init__(self):
        self.dropped = None     # reason of the last drop, None after an accepted trajectory
        self.after_reset = False

    def drop(self, reason):
        """Record a drop; return the text for the log and /diagnostics."""
        self.dropped = reason
        self.after_reset = False
        return (f'trajectory dropped: {reason}; holding the measured position '
                '(zero velocity) until a new trajectory is accepted')

    def reset(self):
        """Record a ``~/reset``: holding, status OK."""
        self.dropped = None
        self.after_reset = True

    def accepted(self):
        """End the hold: a new trajectory was accepted."""
        self.dropped = None
        self.after_reset = False

    def idle_status(self):
        """Return (Status code, reason) to report while no trajectory is active."""
        if self.dropped is not None:
            return (Status.TRAJECTORY_DROPPED, f'holding the measured position: trajectory '
                    f'dropped ({self.dropped}); send a new trajectory')
        if self.after_reset:
            return (Status.HOLDING_AFTER_RESET, 'holding the measured position after ~/reset; '
                    'send a new trajectory')
        return IDLE
