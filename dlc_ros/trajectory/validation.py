"""
Side-effect-free validation of a desired trajectory (DESIGN.md section 2.1).

Works on plain arrays extracted from a ``MultiDOFJointTrajectory`` (see
``dlc_ros.ros.conversions.trajectory_arrays``) so it can be tested without
ROS.  The frame must be exactly ``base``: an empty ``frame_id`` is rejected
too, because a trajectory in an unknown frame would be tracked in the wrong
place (DESIGN.md: "wrong frame" is rejected).

:func:`validate_trajectory` checks the message itself; :func:`stamp_problem`
and :func:`motion_problem` check it against the controller's clock and the
arm (reach, implied Cartesian speed and acceleration, docs/interface.md).
"""

from dataclasses import dataclass

import numpy as np

#: The only joint a desired Cartesian trajectory may name (DESIGN.md 2.1).
TRAJECTORY_JOINT = 'tool0'
#: The only frame accepted for desired positions (REP-103 ``base``).
TRAJECTORY_FRAME = 'base'


def validate_trajectory(joint_names, frame_id, times, positions, velocities=None,
                        transform_counts=None, velocity_counts=None,
                        frame=TRAJECTORY_FRAME, joint=TRAJECTORY_JOINT):
    """
    Check a trajectory; return ``(True, '')`` or ``(False, reason)``.

    Arguments: ``joint_names`` (list of str), ``frame_id`` (str), ``times``
    (K,) seconds from start, ``positions`` (K, 3) m, ``velocities`` (K, 3) m/s
    or None (omitted for every point), ``transform_counts`` / ``velocity_counts``
    (K,) how many transforms / velocities each point carried (None: not
    checked).  Checks, in order: joint names, frame, empty, per-point counts,
    times (finite, >= 0, strictly increasing), positions and velocities finite.
    """
    names = list(joint_names)
    if names != [joint]:
        return False, f'joint_names must be [{joint!r}], got {names!r}'
    if frame_id != frame:
        return False, f'header.frame_id must be {frame!r}, got {frame_id!r}'
    t = np.asarray(times, dtype=float).reshape(-1)
    k = len(t)
    if k == 0:
        return False, 'trajectory has no points'
    if transform_counts is not None:
        bad = [i for i, c in enumerate(transform_counts) if c != 1]
        if bad:
            return False, (f'point {bad[0]} has {transform_counts[bad[0]]} transforms, '
                           'expected 1 (one per joint name)')
    if velocity_counts is not None:
        counts = set(int(c) for c in velocity_counts)
        if not counts <= {0, 1} or len(counts) > 1:
            return False, ('velocities must be given for every point (1 each) or for none, '
                           f'got counts {sorted(counts)}')
    p = np.asarray(positions, dtype=float)
    if p.shape != (k, 3):
        return False, f'positions must have shape ({k}, 3), got {p.shape}'
    if not np.all(np.isfinite(t)):
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        return False, f'point {i}: time_from_start is not finite'
    if t[0] < 0.0:
        return False, f'point 0: time_from_start {t[0]} s is negative'
    if k > 1 and not np.all(np.diff(t) > 0.0):
        i = int(np.flatnonzero(np.diff(t) <= 0.0)[0]) + 1
        return False, (f'time_from_start must increase strictly: point {i} at {t[i]} s '
                       f'after {t[i - 1]} s')
    if not np.all(np.isfinite(p)):
        i = int(np.flatnonzero(~np.all(np.isfinite(p), axis=1))[0])
        return False, f'point {i}: position is not finite ({p[i].tolist()})'
    if velocities is not None:
        v = np.asarray(velocities, dtype=float)
        if v.shape != (k, 3):
            return False, f'velocities must have shape ({k}, 3), got {v.shape}'
        if not np.all(np.isfinite(v)):
            i = int(np.flatnonzero(~np.all(np.isfinite(v), axis=1))[0])
            return False, f'point {i}: velocity is not finite ({v[i].tolist()})'
    return True, ''


#: A stamp within a day of the wall clock while the controller's clock is
#: not: the sender stamped with system time (no use_sim_time).
_WALL_CLOCK_HINT = 86400.0


@dataclass(frozen=True)
class MotionLimits:
    """
    What a trajectory may ask of the arm (controller parameters, robot description).

    ``reach_centre`` (3,) m and ``reach_radius`` m: the sphere no desired
    point may leave; ``max_speed`` m/s and ``max_acceleration`` m/s^2 of the
    interpolated path; ``max_start_delay`` / ``max_start_age`` s: how far a
    non-zero ``header.stamp`` may lie ahead of / behind the controller's
    clock (the joint-state stamps).
    """

    reach_centre: tuple
    reach_radius: float
    max_speed: float
    max_acceleration: float
    max_start_delay: float
    max_start_age: float


def stamp_problem(stamp, now, limits, wall_now=None):
    """
    Return why a start stamp (s) is refused at controller time ``now`` (s), or ''.

    Zero means "start now" and is always accepted.  ``wall_now`` (s, system
    time) only adds a hint when the stamp looks like wall-clock time.
    """
    if stamp == 0.0:
        return ''
    ahead = stamp - now
    if ahead > limits.max_start_delay:
        where = (f'{ahead:.3f} s ahead of the controller\'s clock (latest joint-state stamp '
                 f'{now:.3f} s; max_start_delay = {limits.max_start_delay:g} s)')
    elif -ahead > limits.max_start_age:
        where = (f'{-ahead:.3f} s behind the controller\'s clock (latest joint-state stamp '
                 f'{now:.3f} s; max_start_age = {limits.max_start_age:g} s)')
    else:
        return ''
    text = f'header.stamp {stamp:.3f} s is {where}'
    if (wall_now is not None and abs(stamp - wall_now) < _WALL_CLOCK_HINT
            and abs(now - wall_now) > _WALL_CLOCK_HINT):
        text += (f'; the stamp is on the wall clock (system time {wall_now:.3f} s), the '
                 'controller runs on the simulator\'s clock: use_sim_time:=true on the sender')
    return text + '; a zero stamp means "start now"'


def motion_problem(trajectory, limits):
    """
    Return why a PiecewiseTrajectory asks too much of the arm, or ''.

    Checks every point against the reach sphere, then the peak speed and
    acceleration of the interpolant (including the move from where the desired
    position is now to the first point).
    """
    p = np.asarray(trajectory.positions, dtype=float)
    centre = np.asarray(limits.reach_centre, dtype=float)
    dist = np.linalg.norm(p - centre, axis=1)
    far = np.flatnonzero(dist > limits.reach_radius)
    if far.size:
        i = int(far[np.argmax(dist[far])])
        return (f'point at t = {trajectory.times[i]:.3f} s, {np.round(p[i], 4).tolist()} m, '
                f'is {dist[i]:.3f} m from the shoulder {np.round(centre, 4).tolist()} m: beyond '
                f'the arm\'s reach of {limits.reach_radius:.3f} m (robot description)')
    speed, t_speed = trajectory.peak_speed()
    if speed > limits.max_speed:
        return (f'implied Cartesian speed {speed:.3g} m/s at t = {t_speed:.3f} s exceeds '
                f'max_trajectory_speed = {limits.max_speed:g} m/s')
    acc, t_acc = trajectory.peak_acceleration()
    if acc > limits.max_acceleration:
        return (f'implied Cartesian acceleration {acc:.3g} m/s^2 at t = {t_acc:.3f} s '
                f'exceeds max_trajectory_acceleration = {limits.max_acceleration:g} m/s^2')
    return ''
