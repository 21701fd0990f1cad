"""Trajectory admission and drop-and-hold rules (no ROS): reach, speed, stamps, jumps."""

import math

import numpy as np
import pytest

from dlc_ros.nodes.motion_hold import Hold, IDLE, JointContinuity
from dlc_ros.robots.limits import limits_of, reach_sphere
from dlc_ros.robots import ur5e
from dlc_ros.trajectory.sampler import PiecewiseTrajectory
from dlc_ros.trajectory.validation import motion_problem, MotionLimits, stamp_problem

HOME_X = ur5e.tool0_position(ur5e.HOME_Q)
ROBOT = limits_of('ur5e')
LIMITS = MotionLimits(tuple(ROBOT.reach_centre), ROBOT.reach_radius, 1.0, 5.0, 30.0, 1.0)


def test_reach_sphere_covers_every_configuration_and_is_tight():
    lim = np.asarray(ur5e.POSITION_LIMITS)
    # other samples than the ones it was derived from, ten times as many
    _, _, sampled, bound = reach_sphere(ur5e.D, ur5e.A, ur5e.ALPHA, -lim, lim,
                                        samples=200000, seed=7)
    np.testing.assert_allclose(ROBOT.reach_centre, [0.0, 0.0, ur5e.D[0]], atol=1e-12)
    assert sampled <= ROBOT.reach_radius <= bound
    assert ROBOT.reach_radius < 1.05 * sampled  # not the loose triangle bound (1.15 m)
    # a stretched arm (shoulder_lift 0, elbow 0) lies inside, near the border
    stretched = ur5e.tool0_position([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert np.linalg.norm(stretched - ROBOT.reach_centre) <= ROBOT.reach_radius
    np.testing.assert_allclose(ROBOT.speed_limits, math.pi)


def _from_home(times, positions, velocities=None):
    return PiecewiseTrajectory(times, positions, velocities, HOME_X, None)


def test_points_beyond_reach_are_refused_with_the_distance():
    reason = motion_problem(_from_home([5.0], [HOME_X + [2.0, 0.0, 0.0]]), LIMITS)
    assert 'beyond the arm\'s reach of 0.988 m' in reason, reason
    assert motion_problem(_from_home([5.0], [HOME_X + [0.0, 0.0, -0.05]]), LIMITS) == ''


def test_ten_centimetres_in_a_tenth_of_a_second_is_refused_for_speed():
    reason = motion_problem(_from_home([0.1], [HOME_X + [0.1, 0.0, 0.0]]), LIMITS)
    assert reason.startswith('implied Cartesian speed 1.5 m/s'), reason
    assert 'max_trajectory_speed = 1 m/s' in reason
    # the same distance in 1 s: 0.15 m/s, 0.6 m/s^2
    assert motion_problem(_from_home([1.0], [HOME_X + [0.1, 0.0, 0.0]]), LIMITS) == ''


def test_acceleration_is_checked_separately():
    # 0.1 m in 0.3 s: 0.5 m/s (fine), 6.7 m/s^2 (not)
    reason = motion_problem(_from_home([0.3], [HOME_X + [0.1, 0.0, 0.0]]), LIMITS)
    assert reason.startswith('implied Cartesian acceleration 6.67 m/s^2'), reason


def test_peak_speed_and_acceleration_match_a_numerical_derivative():
    tr = _from_home([0.4, 1.0], [HOME_X + [0.05, 0.02, 0.0], HOME_X + [0.08, 0.0, -0.03]])
    ts = np.linspace(0.0, 1.0, 20001)
    v = np.array([tr.sample(t)[1] for t in ts])
    a = np.gradient(v, ts, axis=0)
    speed, _ = tr.peak_speed()
    acc, _ = tr.peak_acceleration()
    assert speed == pytest.approx(np.linalg.norm(v, axis=1).max(), rel=2e-3)
    assert acc == pytest.approx(np.linalg.norm(a, axis=1).max(), rel=2e-3)


def test_stamps_far_from_the_controller_clock_name_both_clocks():
    assert stamp_problem(0.0, 123.0, LIMITS) == ''  # start now: always
    assert stamp_problem(150.0, 123.0, LIMITS) == ''  # 27 s ahead
    assert stamp_problem(122.5, 123.0, LIMITS) == ''  # 0.5 s late
    ahead = stamp_problem(313.0, 123.0, LIMITS)
    assert 'header.stamp 313.000 s is 190.000 s ahead of the controller\'s clock' in ahead
    assert 'latest joint-state stamp 123.000 s' in ahead and 'start now' in ahead
    behind = stamp_problem(100.0, 123.0, LIMITS)
    assert '23.000 s behind the controller\'s clock' in behind and 'max_start_age' in behind
    wall = 1.8e9
    text = stamp_problem(wall - 0.01, 12.0, LIMITS, wall_now=wall)
    assert 'wall clock (system time' in text and 'use_sim_time' in text, text
    # on a controller that runs on the wall clock itself, no such hint
    assert stamp_problem(wall + 60.0, wall, LIMITS, wall_now=wall).find('wall clock') < 0


def test_joint_continuity_flags_backwards_clocks_and_jumps_only():
    c = JointContinuity([math.pi] * 3, 0.01)
    q = np.array([0.1, -1.0, 1.2])
    assert c.check(1.0, q) == ''
    assert c.check(1.002, q + 0.006) == ''  # pi rad/s x 2 ms + tolerance = 0.0163 rad
    assert c.check(1.002, q + 0.006) == ''  # repeated stamp, same values
    text = c.check(1.004, q + [0.006, 0.0, 0.1], ['a', 'b', 'c'])
    assert text.startswith('c jumped 0.094 rad in 0.002 s'), text
    back = c.check(0.5, q)
    assert 'clock jumped backwards by 0.504 s' in back, back
    assert c.check(0.502, q) == ''  # a fresh chain on the new clock
    c.forget()
    assert c.check(0.0, q + 1.0) == ''


def test_hold_status_says_why_until_a_new_trajectory():
    h = Hold()
    assert h.idle_status() == IDLE
    text = h.drop('joint-state clock jumped backwards by 3 s')
    assert 'until a new trajectory is accepted' in text
    status, reason = h.idle_status()
    assert status.level == 'WARN' and 'jumped backwards' in reason
    h.reset()
    assert h.idle_status()[0].level == 'OK' and '~/reset' in h.idle_status()[1]
    h.drop('x')
    h.accepted()
    assert h.idle_status() == IDLE
