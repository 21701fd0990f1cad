"""
Play an MCAP back onto topics (executable ``replay``).

::

    replay RUN.mcap [--rate R] [--clock [HZ]] [--topics /a ...] [--start S] [--loop]
                    [--delay S] [--wait-subscribers S]

Publishes the recorded bytes with the recorded spacing (divided by R), the
recorded QoS, optionally ``/clock`` from the log times, starting S seconds
into the recording; exits at the end (or loops).
"""

import argparse
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from dlc_ros.cli import parse
from dlc_ros.recording.msgdefs import DefinitionError
from dlc_ros.recording.reader import NotMcapError
from dlc_ros.recording.replay import Replayer


def build_parser():
    """Return the command-line parser of ``replay``."""
    parser = argparse.ArgumentParser(
        prog='replay', description='Play a recorded MCAP back onto its ROS 2 topics.')
    parser.add_argument('mcap', help='recording to play')
    parser.add_argument('--rate', type=float, default=1.0, help='speed factor (default 1)')
    parser.add_argument('--clock', type=float, nargs='?', const=100.0, default=None,
                        metavar='HZ', help='publish /clock from the log times (default 100 Hz)')
    parser.add_argument('--topics', nargs='+', default=None, help='only these topics')
    parser.add_argument('--start', type=float, default=0.0,
                        help='start offset into the recording (s)')
    parser.add_argument('--loop', action='store_true', help='play again and again')
    parser.add_argument('--delay', type=float, default=0.0,
                        help='seconds to wait before playing (discovery)')
    parser.add_argument('--wait-subscribers', type=float, default=0.0, metavar='S',
                        help='wait up to S s for every topic to have a subscriber')
    return parser


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros replay``."""
    args, ros_args = parse(build_parser(), argv)
    rclpy.init(args=['replay', *ros_args])
    node = Node('replay')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    replayer = None
    status = 0
    try:
        replayer = Replayer(node, args.mcap, rate=args.rate, topics=args.topics,
                            start=args.start, clock=args.clock is not None,
                            clock_rate=args.clock or 100.0, loop=args.loop)
        if not replayer.recording.complete:
            if not replayer.recording.recovered:
                # nothing readable at all: an unreadable file, not a killed recording
                raise ValueError(f'unreadable: {replayer.recording.describe()}')
            print(f'replay: warning: {replayer.recording.describe()}', file=sys.stderr)
        spinner.start()
        if args.wait_subscribers > 0.0:
            replayer.wait_for_subscribers(args.wait_subscribers)
        if args.delay > 0.0:
            time.sleep(args.delay)
        print(f'replay: {len(replayer.messages)} messages on {len(replayer.topics)} topics, '
              f'{replayer.duration:.3f} s at rate {args.rate:g}', flush=True)
        counts = replayer.play()
        for topic in sorted(counts):
            print(f'  {topic}: {counts[topic]}')
    except (KeyboardInterrupt, ExternalShutdownException):
        if replayer is not None:
            replayer.stop()
    except (NotMcapError, DefinitionError, ValueError, OSError) as exc:
        print(f'replay: error: {exc}', file=sys.stderr)
        status = 1
    finally:
        executor.shutdown(timeout_sec=1.0)
        if spinner.is_alive():
            spinner.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == '__main__':
    sys.exit(main())
