"""
Side-effect-free validation of a desired trajectory (DESIGN.md section 2.1).

Works on plain arrays extracted from a ``MultiDOFJointTrajectory`` (see
``dlc_ros.ros.conversions.trajectory_arrays``) so it can be tested without
ROS.  The frame must be exactly ``base``: an empty ``frame_id`` is rejected
too, because a trajectory in an unknown frame would be tracked in the wrong
place (DESIGN.md: "wrong frame" is rejected).
"""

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
