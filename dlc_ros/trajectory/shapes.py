r"""
Desired task-space paths with analytic velocities (DESIGN.md section 5).

Every function maps times ``t`` (shape (K,), seconds from the path's own
start) to ``(positions (K, 3), velocities (K, 3))`` in metres and m/s, frame
``base``.  Times outside the path's duration are clipped, so the path holds
its end points there.

The lemniscate of Bernoulli is the target of the paper's experiment
(Matsuno and Cheah, Section 4):

.. math::

    x_d(t) = c + \frac{\cos\theta}{1 + \sin^2\theta}(r_1 + \sin\theta\, r_2),
    \qquad \theta(t) = 2\pi(-2(t/T)^3 + 3(t/T)^2).
"""

import numpy as np

from dlc_ros.trajectory.profiles import quintic, smooth_cubic

#: Lemniscate centre c, m (Section 4).
PAPER_CENTRE = np.array([-0.5, -0.3, -0.1])
#: Lemniscate axis r1, m (Section 4).
PAPER_R1 = np.array([0.1, 0.01, 0.05])
#: Lemniscate axis r2, m (Section 4).
PAPER_R2 = np.array([0.01, 0.05, 0.1])
#: Home position of the experiment, m (Section 4).
PAPER_HOME_POSITION = np.array([0.2672, -0.5157, 0.5309])
#: Initial position the robot is first moved to, m (Section 4).
PAPER_INITIAL_POSITION = np.array([-0.4070, -0.3000, 0.1940])
#: Lap period T of the lemniscate, s (DESIGN.md section 5 default).
PAPER_PERIOD = 20.0


def _lap_phase(t, period, laps):
    """Return (u in [0, 1] within the current lap, clipped t) for lap timing."""
    t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, period * laps)
    lap = np.minimum(np.floor(t / period), laps - 1)
    return (t - lap * period) / period, t


def lemniscate_point(theta, centre=PAPER_CENTRE, r1=PAPER_R1, r2=PAPER_R2):
    """
    Return (x (K, 3), dx/dtheta (K, 3)) of the lemniscate at angles theta (K,).

    With f = cos/(1 + sin^2) and g = sin cos/(1 + sin^2),
    x = c + f r1 + g r2, f' = -sin(3 - sin^2)/(1 + sin^2)^2 and
    g' = (cos 2theta (1 + sin^2) - sin^2 2theta / 2)/(1 + sin^2)^2.
    """
    theta = np.atleast_1d(np.asarray(theta, dtype=float))
    s, c = np.sin(theta), np.cos(theta)
    den = 1.0 + s ** 2
    f = c / den
    g = s * c / den
    df = -s * (3.0 - s ** 2) / den ** 2
    dg = (np.cos(2.0 * theta) * den - 0.5 * np.sin(2.0 * theta) ** 2) / den ** 2
    r1, r2 = np.asarray(r1, float), np.asarray(r2, float)
    x = np.asarray(centre, float) + f[:, None] * r1 + g[:, None] * r2
    dx = df[:, None] * r1 + dg[:, None] * r2
    return x, dx


def lemniscate_theta(t, period=PAPER_PERIOD, laps=1):
    """
    Return (theta (K,), dtheta/dt (K,)) of the paper's angle law per lap.

    Each lap k runs theta from 2 pi k to 2 pi (k + 1) with the smooth cubic, so
    the desired velocity is zero at every lap boundary.
    """
    u, t = _lap_phase(t, period, laps)
    s, ds = smooth_cubic(u)
    lap = np.minimum(np.floor(t / period), laps - 1)
    return 2.0 * np.pi * (lap + s), 2.0 * np.pi * ds / period


def lemniscate(t, period=PAPER_PERIOD, laps=1, centre=PAPER_CENTRE, r1=PAPER_R1,
               r2=PAPER_R2):
    """Return (positions (K, 3), velocities (K, 3)) of the paper's lemniscate."""
    theta, dtheta = lemniscate_theta(t, period, laps)
    x, dx = lemniscate_point(theta, centre, r1, r2)
    return x, dx * dtheta[:, None]


def lemniscate_start(centre=PAPER_CENTRE, r1=PAPER_R1):
    """Return x_d(0) = c + r1 (3,), the lemniscate's first point."""
    return np.asarray(centre, float) + np.asarray(r1, float)


def move(t, start, goal, duration):
    """
    Return a minimum-jerk straight move from ``start`` (3,) to ``goal`` (3,).

    Positions and velocities (K, 3) for times t (K,) in [0, duration].
    """
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    u = np.atleast_1d(np.asarray(t, dtype=float)) / duration
    s, ds = quintic(u)
    return start + s[:, None] * (goal - start), (ds / duration)[:, None] * (goal - start)


def plane_basis(normal):
    """
    Return (u (3,), v (3,)): an orthonormal basis of the plane normal to ``normal``.

    u is the base x axis projected into the plane (y if x is nearly normal) and
    v = n x u, so a circle runs counter-clockwise about ``normal``.
    """
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - np.dot(ref, n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def circle(t, centre, radius, normal=(0.0, 0.0, 1.0), period=10.0, laps=1):
    """
    Return a circle of ``radius`` about ``centre`` in the plane normal to ``normal``.

    The angle follows the same smooth cubic per lap as the lemniscate, so the
    circle starts and ends each lap at rest at centre + radius u (see
    :func:`plane_basis`).  Positions and velocities have shape (K, 3).
    """
    u_lap, t = _lap_phase(t, period, laps)
    s, ds = smooth_cubic(u_lap)
    phi, dphi = 2.0 * np.pi * s, 2.0 * np.pi * ds / period
    u, v = plane_basis(normal)
    c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
    pos = np.asarray(centre, float) + radius * (c * u + sn * v)
    vel = radius * dphi[:, None] * (-sn * u + c * v)
    return pos, vel
