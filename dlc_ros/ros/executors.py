"""
The rclpy executor an executable spins (``--executor``): the measured choice.

- ``single``: rclpy.executors.SingleThreadedExecutor (Python wait-set loop;
  rebuilds the wait set for every callback);
- ``events``: rclpy.experimental.EventsExecutor (C++ event queue; rclpy
  marks it experimental);
- ``lean``: dlc_ros.ros.lean_executor.LeanExecutor (one cached wait set,
  every ready callback of a wait run at once).

docs/realtime.md has the measurements behind the default.
"""

EXECUTORS = ('single', 'events', 'lean')
DEFAULT_EXECUTOR = 'lean'


def make_executor(kind=DEFAULT_EXECUTOR, context=None, drain=False):
    """
    Return a new executor of ``kind`` (one of EXECUTORS) for ``context``.

    ``drain`` (lean only): take every queued message of a ready subscription
    per wait (throughput before latency: the recorder).
    """
    if kind == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    if kind == 'lean':
        from dlc_ros.ros.lean_executor import LeanExecutor
        return LeanExecutor(context=context, drain=drain)
    raise ValueError(f'executor {kind!r} is not one of {list(EXECUTORS)}')


def add_executor_argument(parser):
    """Add ``--executor {single,events,lean}`` to an executable's argparse parser."""
    parser.add_argument('--executor', choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                        help=f'rclpy executor (default {DEFAULT_EXECUTOR}; see docs/realtime.md)')
