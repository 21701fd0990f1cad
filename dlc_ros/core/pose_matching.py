r"""
Match a slow, late pose with the joint state of its stamp (no rclpy).

A camera-like sensor measures the task position x more slowly than the
joint states arrive and publishes it late, stamped with its measurement time
t_m (issue 14).  The controllers' estimators (eq1 observers and eq9-eq261 of
the deep controller, the secant pairs of A4, the regressor of A2) need x, q
and qdot *of the same instant*: a stale x next to a fresh q reads as a
Jacobian error.  So the controller steps once per new pose, on the joint
state of the pose's stamp, and holds its command in between:

* joint states (t, q, qdot) are kept for ``horizon`` seconds;
* a new pose (t_m, x) is matched when a joint state at or after t_m has
  arrived: q(t_m), qdot(t_m) are interpolated linearly between the two
  joint states around t_m (exact when the stamps coincide, as in the
  simulator);
* the step's dt is t_m minus the previous match's t_m, and its qdot the
  mean joint velocity over that interval,

  .. math:: \bar{\dot q} = \frac{q(t_m) - q(t_{m,prev})}{t_m - t_{m,prev}},

  so the observers' integral of J_hat qdot dt and the measured Delta x cover
  the same interval (the first match after a reset uses qdot(t_m));
* only the newest unmatched pose is kept (a burst of late poses costs one
  step); a pose older than the oldest kept joint state is dropped.

Which measurement is used for what: x (the pose) for the tracking error
x(t_m) - x_d(t_m) and for learning; q(t_m), the mean qdot for J_hat and
learning; the current time t only for the feedforward xdot_d(t) and the k_p
ramp, so the command follows the desired velocity now while the error is
compared at the instant it was measured (the error dynamics are
e' = -k_p e(t - tau): stable for k_p tau < pi / 2; 0.5 for k_p = 10 under
the 60 Hz / 30 ms camera).
"""

import collections

import numpy as np

#: One matched measurement: time t_m (s), q, qdot (m,), x (p,), dt (s or None: first).
Match = collections.namedtuple('Match', 't q qdot x dt')


class PoseMatcher:
    """
    Pairs each new pose with the joint state of its stamp (see module docstring).

    :param horizon: seconds of joint states kept (>= the largest latency).
    :param max_gap: a gap between two matched poses longer than this (s)
        starts a new chain (dt None: the caller re-primes its observers).
    """

    def __init__(self, horizon=1.0, max_gap=0.1):
        if not (horizon > 0.0 and max_gap > 0.0):
            raise ValueError(f'horizon and max_gap must be > 0, got {horizon}, {max_gap}')
        self.horizon = float(horizon)
        self.max_gap = float(max_gap)
        self.reset()

    def reset(self):
        """Forget every joint state, pose and the previous match."""
        self._states = collections.deque()
        self._pose = None
        self._previous = None  # (t_m, q) of the last match
        self.latest_pose_time = None
        self.dropped = 0

    def add_pose(self, t, x):
        """Store a pose (t s, x (p,)) measured at t; older than the last one: ignored."""
        if self.latest_pose_time is not None and t <= self.latest_pose_time:
            return False
        if self._pose is not None:
            self.dropped += 1  # superseded before a joint state matched it
        self._pose = (float(t), np.array(x, dtype=float))
        self.latest_pose_time = float(t)
        return True

    def add_joint_state(self, t, q, qdot):
        """Store a joint state; return the Match of a waiting pose, or None."""
        states = self._states
        states.append((float(t), np.array(q, dtype=float), np.array(qdot, dtype=float)))
        while states[0][0] < t - self.horizon:
            states.popleft()
        return self.match()

    def match(self):
        """Return the Match of the waiting pose if the joint states cover its stamp."""
        if self._pose is None or not self._states or self._states[-1][0] < self._pose[0]:
            return None
        t_m, x = self._pose
        self._pose = None
        q, qdot = self._interpolate(t_m)
        if q is None:
            self.dropped += 1
            return None
        dt, prev = None, self._previous
        if prev is not None and 0.0 < t_m - prev[0] <= self.max_gap:
            dt = t_m - prev[0]
            qdot = (q - prev[1]) / dt
        self._previous = (t_m, q)
        return Match(t_m, q, qdot, x, dt)

    def _interpolate(self, t):
        """Return (q, qdot) at t from the bracketing joint states, or (None, None)."""
        states = self._states
        if t < states[0][0]:
            return None, None
        for i in range(len(states) - 1, -1, -1):  # t is recent: search from the end
            t0, q0, v0 = states[i]
            if t0 <= t:
                if t0 == t or i + 1 == len(states):
                    return q0.copy(), v0.copy()
                t1, q1, v1 = states[i + 1]
                w = (t - t0) / (t1 - t0)
                return q0 + w * (q1 - q0), v0 + w * (v1 - v0)
        return None, None
