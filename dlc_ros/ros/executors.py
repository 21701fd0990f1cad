"""
The rclpy executor an executable spins (``--executor``): the measured choice.

- ``single``: rclpy.executors.SingleThreadedExecutor (Python wait-set loop;
  rebuilds the wait set for every callback);
- ``events``: rclpy.experimental.EventsExecutor (C++ event queue; rclpy
  marks it experimental).

docs/realtime.md has the measurements behind the default.
"""

EXECUTORS = ('single', 'events')
DEFAULT_EXECUTOR = 'single'


def make_executor(kind=DEFAULT_EXECUTOR, context=None):
    """Return a new executor of ``kind`` (one of EXECUTORS) for ``context``."""
    if kind == 'single':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor(context=context)
    if kind == 'events':
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    raise ValueError(f'executor {kind!r} is not one of {list(EXECUTORS)}')


def add_executor_argument(parser):
    """Add ``--executor {single,events}`` to an executable's argparse parser."""
    parser.add_argument('--executor', choices=EXECUTORS, default=DEFAULT_EXECUTOR,
                        help=f'rclpy executor (default {DEFAULT_EXECUTOR}; see docs/realtime.md)')
