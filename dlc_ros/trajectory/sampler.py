"""
Sampling a piecewise desired trajectory (DESIGN.md section 2.1).

Between points the position is the cubic Hermite interpolant of the points'
positions and velocities, so x_d is C1 and xdot_d is exactly its derivative.
Where a message omits velocities they are estimated from the positions
(three-point derivative of the parabola through neighbours, zero at the first
and last point) and the interpolant is differentiated the same way.

Time conventions, as ros2_control's JointTrajectoryController uses them:

* before the first point: hold the first point (velocity zero);
* after the last point: hold the final position (velocity zero);
* a single point is a set-point;
* a prefix point (the current desired or measured position) may be given for
  time 0, so a first point with ``time_from_start`` > 0 is reached smoothly.
"""

import numpy as np


def estimate_velocities(times, positions, first=None):
    """
    Return velocities (K, 3) for ``positions`` (K, 3) at ``times`` (K,).

    Interior points use the derivative of the parabola through the point and
    its neighbours (exact for quadratics on any spacing); the last point gets
    zero (the trajectory ends at rest) and the first ``first`` or zero.
    """
    t = np.asarray(times, float)
    p = np.asarray(positions, float)
    v = np.zeros_like(p)
    if len(t) > 2:
        h = np.diff(t)[:, None]
        d = np.diff(p, axis=0) / h
        h0, h1 = h[:-1], h[1:]
        v[1:-1] = (h1 * d[:-1] + h0 * d[1:]) / (h0 + h1)
    if first is not None:
        v[0] = first
    return v


class PiecewiseTrajectory:
    """
    A desired trajectory: K points (times (K,), positions (K, 3), velocities).

    ``times`` are seconds from the trajectory's start and strictly increasing
    (validate first, see :mod:`dlc_ros.trajectory.validation`).
    """

    def __init__(self, times, positions, velocities=None, start_position=None,
                 start_velocity=None):
        t = np.asarray(times, float).reshape(-1)
        p = np.asarray(positions, float).reshape(len(t), 3)
        v = None if velocities is None else np.asarray(velocities, float).reshape(len(t), 3)
        if start_position is not None and t[0] > 0.0:
            sv = np.zeros(3) if start_velocity is None else np.asarray(start_velocity, float)
            t = np.concatenate([[0.0], t])
            p = np.vstack([np.asarray(start_position, float), p])
            if v is not None:
                v = np.vstack([sv, v])
            else:
                v = estimate_velocities(t, p, first=sv)
        elif v is None:
            v = estimate_velocities(t, p)
        self.times, self.positions, self.velocities = t, p, v

    @property
    def duration(self):
        """Return the time of the last point, s."""
        return float(self.times[-1])

    def sample(self, t):
        """
        Return (x_d (3,), xdot_d (3,)) at time ``t`` (s from the start).

        Uses the Hermite basis on segment i with s = (t - t_i) / h_i:
        x = h00 p_i + h10 h v_i + h01 p_{i+1} + h11 h v_{i+1}.
        """
        times = self.times
        if len(times) == 1 or t >= times[-1]:
            return self.positions[-1].copy(), np.zeros(3)
        if t < times[0]:
            return self.positions[0].copy(), np.zeros(3)
        i = int(np.searchsorted(times, t, side='right')) - 1
        h = times[i + 1] - times[i]
        s = (t - times[i]) / h
        p0, p1 = self.positions[i], self.positions[i + 1]
        m0, m1 = self.velocities[i] * h, self.velocities[i + 1] * h
        s2, s3 = s * s, s * s * s
        x = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 \
            + (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * m1
        dx = ((6 * s2 - 6 * s) * p0 + (3 * s2 - 4 * s + 1) * m0
              + (-6 * s2 + 6 * s) * p1 + (3 * s2 - 2 * s) * m1) / h
        return x, dx

    def peak_speed(self, per_segment=32):
        """
        Return (largest |xdot_d| (m/s), time (s)) of the interpolant.

        Each segment's speed is evaluated at ``per_segment + 1`` evenly spaced
        points (the velocity is quadratic in time: within 0.1 % of the true peak).
        """
        if len(self.times) < 2:
            return 0.0, float(self.times[0])
        s = np.linspace(0.0, 1.0, per_segment + 1)[None, :, None]
        p0, p1 = self.positions[:-1, None, :], self.positions[1:, None, :]
        h = np.diff(self.times)[:, None, None]
        m0, m1 = self.velocities[:-1, None, :] * h, self.velocities[1:, None, :] * h
        dx = ((6 * s ** 2 - 6 * s) * p0 + (3 * s ** 2 - 4 * s + 1) * m0
              + (-6 * s ** 2 + 6 * s) * p1 + (3 * s ** 2 - 2 * s) * m1) / h
        speed = np.linalg.norm(dx, axis=2)
        i, j = np.unravel_index(int(np.argmax(speed)), speed.shape)
        t = self.times[i] + s[0, j, 0] * (self.times[i + 1] - self.times[i])
        return float(speed[i, j]), float(t)

    def peak_acceleration(self):
        """
        Return (largest |xddot_d| (m/s^2), time (s)) of the interpolant.

        The acceleration of a cubic Hermite segment is linear in time, so its
        largest norm is at one of the segment's ends: exact.
        """
        if len(self.times) < 2:
            return 0.0, float(self.times[0])
        p0, p1 = self.positions[:-1], self.positions[1:]
        h = np.diff(self.times)[:, None]
        m0, m1 = self.velocities[:-1] * h, self.velocities[1:] * h
        a_start = (-6 * p0 - 4 * m0 + 6 * p1 - 2 * m1) / h ** 2
        a_end = (6 * p0 + 2 * m0 - 6 * p1 + 4 * m1) / h ** 2
        norms = np.stack([np.linalg.norm(a_start, axis=1), np.linalg.norm(a_end, axis=1)])
        k, i = np.unravel_index(int(np.argmax(norms)), norms.shape)
        return float(norms[k, i]), float(self.times[i + k])
