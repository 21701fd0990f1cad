"""
Desired trajectory publisher (executable ``trajectory``), DESIGN.md sections 2.1 and 5.

Publishes one ``trajectory_msgs/MultiDOFJointTrajectory`` on
``/dlc_controller/trajectory`` (joint ``tool0``, frame ``base``, positions and
velocities sampled at ``rate``; ``header.stamp`` zero = "start on receipt")
for ``kind``:

* ``lemniscate``: the paper's lemniscate (Section 4), ``laps`` laps of period
  ``period``; with ``use_approach`` first a minimum-jerk move from
  ``initial_position`` to x_d(0) = c + r1 over ``approach_duration`` and, with
  ``use_start_position``, before that a move from ``start_position`` to
  ``initial_position`` over ``start_duration``;
* ``move``: a straight minimum-jerk move to ``goal`` over ``move_duration``
  (from ``start_position`` if ``use_start_position``, otherwise a single point
  at ``move_duration`` that the controller reaches from where it is);
* ``circle``: ``laps`` laps of period ``period`` of a circle (``circle_centre``,
  ``circle_radius``, plane normal ``circle_normal``), approached from
  ``start_position`` if ``use_start_position``.

The publisher offers RELIABLE + TRANSIENT_LOCAL depth 1 (see ``dlc_ros.ros.qos``),
which matches the controller's default RELIABLE + VOLATILE subscription as
well as its ``trajectory_durability: transient_local`` option.  A volatile
subscription gets only what is published after it matched, so with
``publish_on_start`` the message is published once ``min_subscribers``
subscriptions have matched; it is published again on every call of
``~/start`` (std_srvs/Trigger), which rebuilds it from the current parameters.
"""

import argparse
import sys

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger
from trajectory_msgs.msg import MultiDOFJointTrajectory

from dlc_ros.cli import parse
from dlc_ros.contract import ParamSpec as P, TRAJECTORY
from dlc_ros.ros import conversions, parameters
from dlc_ros.ros.qos import TRAJECTORY_PUB_QOS
from dlc_ros.ros.spin import run_node
from dlc_ros.trajectory import compose, shapes

TOPIC = TRAJECTORY
KINDS = ('lemniscate', 'move', 'circle')


def _vec(name, default, text):
    return P(name, 'double_array', tuple(float(v) for v in default), text + ' (3,), m')


SPECS = (
    P('kind', 'string', 'lemniscate', 'trajectory to publish', choices=KINDS),
    P('rate', 'double', 100.0, 'sampling rate of the published points, Hz', 0.1, 1000.0),
    P('publish_on_start', 'bool', True,
      'publish once after the start, as soon as min_subscribers subscriptions matched'),
    P('min_subscribers', 'integer', 1,
      'publish_on_start waits until this many subscriptions (the controller, a recorder) '
      'matched the topic: a volatile subscription misses what was published before', 1, 100),
    P('period', 'double', shapes.PAPER_PERIOD, 'lap period T (lemniscate, circle), s',
      0.1, 3600.0),
    P('laps', 'integer', 1, 'number of laps (lemniscate, circle)', 1, 1000),
    _vec('centre', shapes.PAPER_CENTRE, 'lemniscate centre c'),
    _vec('r1', shapes.PAPER_R1, 'lemniscate axis r1'),
    _vec('r2', shapes.PAPER_R2, 'lemniscate axis r2'),
    P('use_approach', 'bool', True,
      'lemniscate: first move from initial_position to x_d(0) = c + r1'),
    _vec('initial_position', shapes.PAPER_INITIAL_POSITION,
         'lemniscate approach start (paper Section 4 initial position)'),
    P('approach_duration', 'double', 5.0, 'duration of the move to the shape start, s',
      0.01, 3600.0),
    P('use_start_position', 'bool', False,
      'begin with a move from start_position (lemniscate: to initial_position)'),
    _vec('start_position', shapes.PAPER_HOME_POSITION, 'first point of the trajectory'),
    P('start_duration', 'double', 5.0,
      'lemniscate: duration of the move start_position -> initial_position, s', 0.01, 3600.0),
    _vec('goal', shapes.PAPER_HOME_POSITION, 'move: target point'),
    P('move_duration', 'double', 5.0, 'move: duration, s', 0.01, 3600.0),
    _vec('circle_centre', shapes.PAPER_HOME_POSITION - [0.0, 0.0, 0.05], 'circle centre'),
    P('circle_radius', 'double', 0.05, 'circle radius, m', 1e-4, 2.0),
    P('circle_normal', 'double_array', (0.0, 0.0, 1.0), 'circle plane normal (3,)'),
)


def build_plan(p):
    """
    Return the (times, positions, velocities-or-None, shape_start) for parameters ``p``.

    Pure function of the parameter dict; raises ValueError on bad geometry.
    """
    for name in ('centre', 'r1', 'r2', 'initial_position', 'start_position', 'goal',
                 'circle_centre', 'circle_normal'):
        if len(p[name]) != 3 or not np.all(np.isfinite(p[name])):
            raise ValueError(f'{name} must be 3 finite numbers, got {list(p[name])}')
    start = np.array(p['start_position']) if p['use_start_position'] else None
    kind = p['kind']
    if kind == 'lemniscate':
        plan = compose.lemniscate_plan(
            p['period'], p['laps'], p['rate'], p['centre'], p['r1'], p['r2'],
            initial_position=p['initial_position'] if p['use_approach'] else None,
            approach_duration=p['approach_duration'], start_position=start,
            start_duration=p['start_duration'])
    elif kind == 'circle':
        if np.linalg.norm(p['circle_normal']) < 1e-9:
            raise ValueError('circle_normal must not be zero')
        plan = compose.circle_plan(p['circle_centre'], p['circle_radius'], p['circle_normal'],
                                   p['period'], p['laps'], p['rate'], start,
                                   p['approach_duration'])
    elif kind == 'move':
        if start is None:
            # one point: the controller interpolates from its current position
            return (np.array([p['move_duration']]), np.array([p['goal']]), None, 0.0)
        plan = compose.move_plan(start, p['goal'], p['move_duration'], p['rate'])
    else:
        raise ValueError(f'kind={kind!r} is not one of {list(KINDS)}')
    return plan.times, plan.positions, plan.velocities, plan.shape_start


class TrajectoryNode(Node):
    """Publishes the desired trajectory of ``kind`` (see module docstring)."""

    def __init__(self, node_name='dlc_trajectory', *, context=None, parameter_overrides=None,
                 **kwargs):
        super().__init__(node_name, context=context, parameter_overrides=parameter_overrides,
                         **kwargs)
        parameters.declare(self, SPECS)
        self.add_on_set_parameters_callback(parameters.vetting_callback(
            lambda changes: parameters.check_choices(SPECS, changes)))
        self._pub = self.create_publisher(MultiDOFJointTrajectory, TOPIC, TRAJECTORY_PUB_QOS)
        self.create_service(Trigger, '~/start', self._on_start)
        self.published = 0
        self.last_shape_start = None
        self._start_timer = None
        if self.get_parameter('publish_on_start').value:
            self._start_timer = self.create_timer(0.05, self._publish_when_matched)
            # The subscription is volatile: say what the node waits for, so a
            # silent wait is not mistaken for a hang.
            self.get_logger().info(
                f'{self.get_parameter("kind").value} trajectory: publishing on {TOPIC} once '
                f'{self.get_parameter("min_subscribers").value} subscription(s) matched')
        else:
            self.get_logger().info(f'ready: call ~/start to publish on {TOPIC}')

    def _publish_when_matched(self):
        if self._pub.get_subscription_count() < self.get_parameter('min_subscribers').value:
            return
        self.destroy_timer(self._start_timer)
        ok, text = self.publish_trajectory()
        if not ok:
            self.get_logger().error(text)

    def _params(self):
        return {s.name: parameters.plain_value(self.get_parameter(s.name).value) for s in SPECS}

    def publish_trajectory(self):
        """Build the trajectory from the parameters and publish it; return (ok, text)."""
        try:
            times, pos, vel, shape_start = build_plan(self._params())
        except ValueError as exc:
            return False, f'cannot build trajectory: {exc}'
        self._pub.publish(conversions.trajectory_msg(times, pos, vel))
        self.published += 1
        self.last_shape_start = shape_start
        text = (f'published {self.get_parameter("kind").value} trajectory: {len(times)} points,'
                f' {times[-1]:.2f} s, shape starts at {shape_start:.2f} s')
        self.get_logger().info(text)
        return True, text

    def _on_start(self, request, response):
        response.success, response.message = self.publish_trajectory()
        return response


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros trajectory``."""
    parser = argparse.ArgumentParser(
        prog='trajectory',
        description='Publish a desired tool0 trajectory (lemniscate, move or circle) on '
                    f'{TOPIC}. Configure with --ros-args -p kind:=... or --params-file.')
    _, ros_args = parse(parser, argv)
    rclpy.init(args=['trajectory', *ros_args])
    return run_node('trajectory', TrajectoryNode, SingleThreadedExecutor())


if __name__ == '__main__':
    sys.exit(main())
