"""
Composite trajectories: segments sampled at a fixed rate into point lists.

A segment is ``(duration, fn)`` with ``fn(t_local (K,)) -> (positions (K, 3),
velocities (K, 3))``.  :func:`sample_segments` concatenates segments into the
arrays a ``MultiDOFJointTrajectory`` carries (times from the start, positions,
velocities), sharing each boundary point once.

:func:`lemniscate_plan` builds the paper's experiment (Matsuno and Cheah,
Section 4; DESIGN.md section 5): the robot is first moved to the initial
position x = [-0.4070, -0.3000, 0.1940] m, which is 0.24 m from the
lemniscate's start c + r1.  A step that large in x_d would saturate the region
controller (the region error of eq16 grows with (dx / b)^N, b = 1 mm), so the
plan inserts smooth approach moves before the laps and returns the time at
which the first lap starts (used for per-lap metrics).
"""

from dataclasses import dataclass
import math

import numpy as np

from dlc_ros.trajectory import shapes


@dataclass(frozen=True)
class Plan:
    """A sampled trajectory: times (K,), positions (K, 3), velocities (K, 3)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    #: Time (s from the plan's start) at which the main shape begins.
    shape_start: float = 0.0

    @property
    def duration(self):
        """Return the time of the last point, s."""
        return float(self.times[-1])


def sample_segments(segments, rate):
    """
    Sample ``segments`` at ``rate`` Hz (at least one interval per segment).

    Returns (times (K,), positions (K, 3), velocities (K, 3), starts) where
    ``starts`` lists each segment's start time.  Every segment is sampled on a
    uniform grid that includes both of its ends, so boundaries are exact.
    """
    if rate <= 0.0:
        raise ValueError(f'rate must be > 0 Hz, got {rate}')
    times, pos, vel, starts = [], [], [], []
    t0 = 0.0
    for i, (duration, fn) in enumerate(segments):
        if not duration > 0.0:
            raise ValueError(f'segment {i}: duration must be > 0 s, got {duration}')
        n = max(1, math.ceil(duration * rate - 1e-9))
        local = np.linspace(0.0, duration, n + 1)
        if i > 0:
            local = local[1:]  # the previous segment's end point is this one's start
        p, v = fn(local)
        times.append(t0 + local)
        pos.append(p)
        vel.append(v)
        starts.append(t0)
        t0 += duration
    return np.concatenate(times), np.concatenate(pos), np.concatenate(vel), starts


def approach_segments(waypoints, durations):
    """
    Return minimum-jerk move segments through ``waypoints`` (list of (3,)).

    ``durations`` has one entry per move (len(waypoints) - 1).
    """
    if len(durations) != len(waypoints) - 1:
        raise ValueError('need one duration per move between waypoints')
    segs = []
    for a, b, d in zip(waypoints[:-1], waypoints[1:], durations):
        a, b = np.asarray(a, float), np.asarray(b, float)
        segs.append((float(d), lambda t, a=a, b=b, d=float(d): shapes.move(t, a, b, d)))
    return segs


def plan(shape_segments, rate, waypoints=(), durations=()):
    """
    Sample approach moves through ``waypoints`` followed by ``shape_segments``.

    The last waypoint must be the shape's start point; with no waypoints the
    plan is the shape alone.  Returns a :class:`Plan` whose ``shape_start`` is the total
    approach duration.
    """
    segs = approach_segments(list(waypoints), list(durations)) if waypoints else []
    t, p, v, starts = sample_segments(segs + list(shape_segments), rate)
    return Plan(t, p, v, float(starts[len(segs)]))


def lemniscate_plan(period=shapes.PAPER_PERIOD, laps=1, rate=100.0,
                    centre=shapes.PAPER_CENTRE, r1=shapes.PAPER_R1, r2=shapes.PAPER_R2,
                    initial_position=None, approach_duration=5.0,
                    start_position=None, start_duration=5.0):
    """
    Build the paper's experiment trajectory as a :class:`Plan`.

    Segments, in order: [start_position -> initial_position over
    ``start_duration``] (only if both are given) -> [initial_position (or
    start_position) -> x_d(0) = c + r1 over ``approach_duration``] (only if
    either is given) -> ``laps`` laps of the lemniscate of period ``period``.
    ``Plan.shape_start`` is the time the first lap starts.
    """
    x0 = shapes.lemniscate_start(centre, r1)
    waypoints = [np.asarray(p, float) for p in (start_position, initial_position)
                 if p is not None]
    durations = []
    if len(waypoints) == 2:
        durations.append(start_duration)
    if waypoints:
        waypoints.append(x0)
        durations.append(approach_duration)

    def lap_fn(t):
        return shapes.lemniscate(t, period, laps, centre, r1, r2)

    return plan([(period * laps, lap_fn)], rate, waypoints, durations)


def circle_plan(centre, radius, normal=(0.0, 0.0, 1.0), period=10.0, laps=1, rate=100.0,
                start_position=None, approach_duration=5.0):
    """Build a circle :class:`Plan`, with an approach move from ``start_position``."""
    first, _ = shapes.circle([0.0], centre, radius, normal, period, laps)
    waypoints = [] if start_position is None else [np.asarray(start_position, float), first[0]]
    durations = [approach_duration] if waypoints else []

    def lap_fn(t):
        return shapes.circle(t, centre, radius, normal, period, laps)

    return plan([(period * laps, lap_fn)], rate, waypoints, durations)


def move_plan(start, goal, duration, rate=100.0):
    """Build a minimum-jerk straight move :class:`Plan` from ``start`` to ``goal``."""
    return plan(approach_segments([start, goal], [duration]), rate)
