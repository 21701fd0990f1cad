"""
Record topics to MCAP (executable ``recorder``).

::

    recorder --output RUN.mcap [--topics /a /b ...] [--metadata key=value ...]
             [--compression zstd|lz4|none] [--chunk-size BYTES] [--flush-period S]
             [--scheduling batch|other|idle|fifo:N] [--tapped TOPIC ...] [--merge SPOOL ...]

Without ``--topics`` every topic discovered is recorded, also ones that
appear later.  SIGINT/SIGTERM finish the file (summary, statistics) and print
the per-topic counts (received == written), after taking what the
subscriptions still hold: until nothing arrived for ``--drain-quiet`` s (at
most ``--drain-limit`` s).  A recorder lagging on a loaded machine has messages
acknowledged (queued in its readers) but not yet taken; stopping at once
lost them (issue 17).  A write error (a full disk)
ends the recording: one ERROR, the file stays readable up to the last flush,
exit code 1.  ``--metadata`` pairs go into a
metadata record named ``dlc_ros``.  ``--tapped`` topics are left to their
nodes' in-process taps (parameter ``record_tap``, dlc_ros.recording.tap) and
their ``--merge`` spools copied in at the stop.  ``--scheduling batch`` (SCHED_BATCH)
keeps the recorder's wake-ups from preempting the control loop
(dlc_ros.ros.scheduling).
"""

import argparse
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dlc_ros.cli import parse
from dlc_ros.recording.mcap_sink import COMPRESSION
from dlc_ros.recording.recorder import Recorder
from dlc_ros.recording.tap import read_spool, TapError
from dlc_ros.ros import scheduling
from dlc_ros.ros.executors import add_executor_argument, make_executor
from dlc_ros.ros.spin import freeze_heap, spin_until_stopped, StopOnSignal


#: s between two waits of the lean executor (recording latency, not loss)
BATCH_PAUSE = 0.005


def build_parser():
    """Return the command-line parser of ``recorder``."""
    parser = argparse.ArgumentParser(
        prog='recorder', description='Record ROS 2 topics to an MCAP file (rosbag2 layout).')
    parser.add_argument('--output', '-o', required=True, help='MCAP file to write')
    parser.add_argument('--topics', nargs='+', default=None,
                        help='topics to record (default: every topic discovered)')
    parser.add_argument('--metadata', nargs='+', default=[], metavar='KEY=VALUE',
                        help="key/value pairs written in the 'dlc_ros' metadata record")
    parser.add_argument('--compression', choices=sorted(COMPRESSION), default='zstd',
                        help='chunk compression (default zstd)')
    parser.add_argument('--chunk-size', type=int, default=1 << 20,
                        help='uncompressed chunk size in bytes (default 1 MiB)')
    parser.add_argument('--flush-period', type=float, default=1.0,
                        help='seconds between flushes; a killed recorder loses at most this')
    parser.add_argument('--drain-quiet', type=float, default=0.5,
                        help='at the stop, take the queued messages of a topic until none '
                        'came on it for this long, s (default 0.5)')
    parser.add_argument('--drain-limit', type=float, default=10.0,
                        help='at most this long, s (default 10)')
    add_executor_argument(parser)
    parser.add_argument('--scheduling', default='other', metavar='CLASS',
                        help='Linux scheduling class of the process: other (default), batch '
                        '(same CPU share, but its wake-ups never preempt the control loop), '
                        'idle, or fifo:N (dlc_ros.ros.scheduling, docs/realtime.md)')
    parser.add_argument('--tapped', nargs='+', default=[], metavar='TOPIC',
                        help='topics (fnmatch patterns) not to subscribe: their nodes record '
                        'them in-process (record_tap, dlc_ros.recording.tap)')
    parser.add_argument('--merge', nargs='+', default=[], metavar='SPOOL',
                        help='tap spools copied into the recording at the stop, once their '
                        'nodes closed them (at most --drain-limit s)')
    parser.add_argument('--include-hidden', action='store_true',
                        help='also record hidden topics (a name part starting with _)')
    return parser


def parse_metadata(pairs):
    """Turn ['k=v', ...] into a dict; raise ValueError naming a bad pair."""
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition('=')
        if not sep or not key:
            raise ValueError(f'--metadata expects KEY=VALUE, got {pair!r}')
        out[key] = value
    return out


def print_counts(output, counts, stream=sys.stdout):
    """Print the per-topic table at the end of a recording."""
    total = sum(c.written for c in counts.values())
    print(f'recorder: wrote {total} messages on {len(counts)} topics to {output}', file=stream)
    width = max([len(t) for t in counts] + [5])
    print(f"  {'topic':<{width}}  {'received':>9}  {'written':>9}  type", file=stream)
    for topic in sorted(counts):
        c = counts[topic]
        print(f'  {topic:<{width}}  {c.received:>9}  {c.written:>9}  {c.type_name}',
              file=stream)


def check_result(output, counts, skipped, stream=None):
    """
    Report topics not recorded; return the exit code (1: nothing written, topics skipped).

    A file without a message is never left silently: with skipped topics it is
    an error (their definitions or types are the likely cause), otherwise a
    warning.
    """
    stream = stream or sys.stderr
    for topic in sorted(skipped):
        print(f'recorder: not recorded: {topic}: {skipped[topic]}', file=stream)
    if sum(c.written for c in counts.values()):
        return 0
    if skipped:
        print(f'recorder: error: {output} holds no message; {len(skipped)} topic(s) '
              'could not be recorded (see above)', file=stream)
        return 1
    print(f'recorder: warning: {output} holds no message (no publisher of a wanted topic '
          'was seen)', file=stream)
    return 0


def drain(executor, recorder, quiet, limit):
    """
    Take the messages the subscriptions held at the stop; return how many.

    A topic is done once a message received (by DDS) after the stop was
    taken, or when nothing came on it for ``quiet`` s; all at most ``limit``
    s.  So a lagging recorder writes its backlog, and one recording live
    publishers still stops at once.
    """
    t_stop = time.time_ns()
    counts = recorder.received()
    start = sum(counts.values())
    t0 = time.monotonic()
    changed = {topic: t0 for topic in counts}
    while time.monotonic() - t0 < limit:
        now = time.monotonic()
        rx = recorder.last_received_ns()
        if all(rx.get(t, 0) >= t_stop or now - changed[t] >= quiet for t in changed):
            break
        executor.spin_once(timeout_sec=min(0.05, quiet))
        new = recorder.received()
        for topic, n in new.items():
            if n != counts.get(topic):
                changed[topic] = time.monotonic()
        counts = new
    return sum(counts.values()) - start


def merge_taps(recorder, paths, limit, stream=sys.stderr):
    """
    Copy the tap spools into the recording, each once its node closed it.

    A node closes its tap when it is destroyed, i.e. around the recorder's
    own stop: wait at most ``limit`` s in all for the end records; a spool
    still open then is copied as far as it is written, with a warning.
    """
    deadline = time.monotonic() + limit
    for path in paths:
        while True:
            try:
                done = read_spool(path)[2]
            except (OSError, TapError):
                done = False
            if done or time.monotonic() >= deadline:
                break
            time.sleep(0.1)
        try:
            count, complete = recorder.merge(path)
        except (OSError, TapError) as exc:
            print(f'recorder: warning: tap {path} not merged: {exc}', file=stream)
            continue
        state = '' if complete else ' (not closed by its node: copied up to its last write)'
        print(f'recorder: merged {count} messages from tap {path}{state}', file=stream)


def stop_on_failure(node, recorder, output):
    """Timer: after a write error (a full disk) log one ERROR and end the node."""
    if recorder.failure is None or not node.context.ok():
        return
    node.get_logger().error(
        f'recording stopped: cannot write {output}: {recorder.failure}; the file is '
        'readable up to the last flush (dlc_ros.recording.reader); exiting with code 1')
    node.context.try_shutdown()


def main(argv=None):
    """Entry point of ``ros2 run dlc_ros recorder``."""
    args, ros_args = parse(build_parser(), argv)
    try:
        metadata = parse_metadata(args.metadata)
    except ValueError as exc:
        print(f'recorder: {exc}', file=sys.stderr)
        return 2
    try:
        scheduling.parse(args.scheduling)
    except ValueError as exc:
        print(f'recorder: {exc}', file=sys.stderr)
        return 2
    # before rclpy.init: the middleware's threads inherit the class
    refused = scheduling.apply(args.scheduling)
    if refused:
        print(f'recorder: {refused}; running in the default class', file=sys.stderr)
    # own signal handling: the context must stay valid to drain the subscriptions
    rclpy.init(args=['recorder', *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    stop = StopOnSignal()
    node = Node('recorder')
    recorder = Recorder(node, args.output, topics=args.topics,
                        metadata={'dlc_ros': metadata} if metadata else None,
                        compression=args.compression, chunk_size=args.chunk_size,
                        flush_period=args.flush_period, include_hidden=args.include_hidden,
                        exclude=args.tapped)
    # drain: one wake-up takes every queued message of a topic (lean executor)
    executor = make_executor(args.executor, drain=True)
    executor.add_node(node)
    code = 0
    try:
        recorder.start()
        freeze_heap()
        node.get_logger().info(f'recording to {args.output}')
        node.create_timer(0.2, lambda: stop_on_failure(node, recorder, args.output))
        # a pause between waits batches the ~10 messages of each control step into one
        # wake-up (the DDS history of every topic holds ~1000 messages meanwhile)
        spin_until_stopped(executor, stop,
                           pause=BATCH_PAUSE if args.executor == 'lean' else 0.0)
        if rclpy.ok() and recorder.failure is None:
            drained = drain(executor, recorder, args.drain_quiet, args.drain_limit)
            if drained:
                print(f'recorder: took {drained} queued messages after the stop',
                      file=sys.stderr)
        if recorder.started and recorder.failure is None:
            merge_taps(recorder, args.merge, args.drain_limit)
    except (OSError, ValueError) as exc:
        print(f'recorder: {exc}', file=sys.stderr)
        code = 1
    finally:
        if recorder.started:
            counts = recorder.stop()
            print_counts(args.output, counts)
            code = max(code, check_result(args.output, counts, recorder.skipped()))
        if recorder.failure is not None:
            code = 1
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
