"""
Spinning an executable's node until SIGINT/SIGTERM, without shutdown races.

rclpy's own signal handler shuts the context down from the signal, while the
executor may be in the middle of building a wait set or converting a callback
argument; that surfaces as ``RCLError`` or a pybind ``RuntimeError`` instead of
``ExternalShutdownException``.  Two remedies, one per kind of executable:

* :func:`spin_until_shutdown` keeps rclpy's handler and treats any error raised
  once the context is no longer valid as the shutdown itself.
* :class:`StopOnSignal` (for nodes that must still publish after the signal,
  like the controller's zero command) replaces the handler by a flag that the
  loop in :func:`spin_until_stopped` polls between callbacks, so no exception
  is ever raised inside rclpy.

:func:`run_node` is the whole life of an executable's node around either.
"""

import gc
import signal
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def spin_until_shutdown(executor, context=None, period=0.1, pause=0.0):
    """
    Spin ``executor`` until its context shuts down; return normally then.

    ``pause`` > 0 s: sleep that long after each spin (batching for a recorder).
    """
    ctx = context or rclpy.get_default_context()
    try:
        if pause > 0.0:
            while ctx.ok():
                executor.spin_once(timeout_sec=period)
                time.sleep(pause)
        elif isinstance(executor, SingleThreadedExecutor):
            executor.spin()
        else:
            # rclpy's EventsExecutor (--executor events) did not deliver callbacks from
            # spin() in the ping-pong; spin_once in a loop does (docs/realtime.md)
            while ctx.ok():
                executor.spin_once(timeout_sec=period)
    except (KeyboardInterrupt, ExternalShutdownException):
        return
    except Exception:
        if ctx.ok():
            raise


class StopOnSignal:
    """SIGINT and SIGTERM set :attr:`event` (installed on construction)."""

    def __init__(self, signals=(signal.SIGINT, signal.SIGTERM)):
        """Install the flag-setting handler for ``signals``."""
        self.event = threading.Event()
        for sig in signals:
            signal.signal(sig, self._handler)

    def _handler(self, signum, frame):
        self.event.set()

    @property
    def requested(self):
        """Return True once a stop signal arrived."""
        return self.event.is_set()


def spin_until_stopped(executor, stop, context=None, period=0.05, pause=0.0):
    """
    Run callbacks until ``stop`` (a StopOnSignal) is requested or the context ends.

    ``pause`` > 0 s: sleep that long after each spin (as :func:`spin_until_shutdown`).
    """
    ctx = context or rclpy.get_default_context()
    while not stop.requested and ctx.ok():
        try:
            executor.spin_once(timeout_sec=period)
            if pause > 0.0:
                time.sleep(pause)
        except (KeyboardInterrupt, ExternalShutdownException):
            return
        except Exception:
            if ctx.ok() and not stop.requested:
                raise
            return


def freeze_heap(collect=True):
    """
    Move every object alive now out of the garbage collector's reach (gc.freeze).

    Called once a node is built: a full collection of the objects of a
    process with rclpy, numpy and MuJoCo loaded took 22-48 ms in the
    controller (11-24 control periods at 500 Hz; ``python -m
    dlc_ros.bench.node_step``, docs/realtime.md), 0.0 ms once frozen: a
    collection then only traverses what was created since.  ``collect``
    first frees the garbage there is (start-up only: it is that slow
    collection).
    """
    if collect:
        gc.collect()
    gc.freeze()


def run_node(name, make_node, executor, stop=None, refused=()):
    """
    Create a node, spin it until shutdown (or ``stop``), destroy it; return the exit code.

    ``executor`` is created by the caller before the node, so a signal during
    the node's start-up finds a valid executor and ends the process as a
    shutdown (0).  An exception of a type in ``refused`` (a parameter refused
    at start-up) prints ``name: reason`` and returns 2; any other exception
    while the context is still valid is re-raised.  The node is destroyed
    (the controller publishes its zero command there) and the context shut
    down in every case.
    """
    node = None
    try:
        node = make_node()
        executor.add_node(node)
        freeze_heap()
        if stop is None:
            spin_until_shutdown(executor)
        else:
            spin_until_stopped(executor, stop)
    except KeyboardInterrupt:
        pass
    except refused as exc:
        print(f'{name}: {type(exc).__name__}: {exc}', file=sys.stderr)
        return 2
    except Exception:  # noqa: B902 - a signal during start-up shut the context down
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        _try_shutdown()
    return 0


def _try_shutdown():
    """Shut the default context down unless rclpy's signal handler just did."""
    try:
        rclpy.try_shutdown()
    except Exception:  # noqa: B902 - RCLError 'rcl_shutdown already called': the race
        if rclpy.ok():
            raise
