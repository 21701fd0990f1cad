"""
Helpers for tests that talk to real nodes over real topics.

* :class:`RosHarness` owns a private ``rclpy`` context (never the global one),
  a single-threaded executor spinning in a background thread (rclpy's, or
  the nodes' own ``lean`` one: ``executor``, or ``DLC_TEST_EXECUTOR`` in the
  environment), and the nodes added to it; it tears them down in order.
* :func:`wait_for` polls a condition with a deadline instead of sleeping.
* :class:`NodeProcess` runs an executable (``python -m module``) as a child
  process in the test's ROS domain and stops it with SIGINT, then SIGKILL.
"""

import os
import signal
import subprocess
import sys
import threading
import time

import rclpy
from rclpy.context import Context

from dlc_ros.ros.executors import make_executor


def wait_for(predicate, timeout=10.0, what='condition', period=0.01):
    """Poll ``predicate`` until it is truthy or ``timeout`` seconds pass."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f'timed out after {timeout:.1f} s waiting for {what}')
        time.sleep(period)


class RosHarness:
    """A private ROS context with a background executor."""

    def __init__(self, domain_id, executor=None):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        # Single-threaded: rclpy's MultiThreadedExecutor hands callbacks over with
        # delays of up to ~100 ms here, which stalls a lockstep loop; the nodes'
        # own executables spin single-threaded too (the lean executor by default).
        kind = executor or os.environ.get('DLC_TEST_EXECUTOR', 'single')
        self.executor = make_executor(kind, context=self.context)
        self._nodes = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while self.context.ok() and not self._stop.is_set():
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - shutdown races end the loop
                if not self.context.ok():
                    break
                raise

    def add(self, node):
        """Spin ``node`` in the harness executor and tear it down at close."""
        self.executor.add_node(node)
        self._nodes.append(node)
        return node

    def node(self, name):
        """Create a plain probe node in the private context."""
        return self.add(rclpy.create_node(name, context=self.context))

    def close(self):
        """Stop the executor, destroy the nodes and shut the context down."""
        # the spin thread first: a callback running while its node is destroyed used
        # the destroyed publisher (RCLError 'publisher pointer is invalid' at teardown)
        self._stop.set()
        self._thread.join(timeout=5.0)
        for node in reversed(self._nodes):
            try:
                self.executor.remove_node(node)
                node.destroy_node()
            except Exception:  # noqa: BLE001 - best effort teardown
                pass
        self._nodes.clear()
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=1.0)


class MatchedPublisher:
    """
    A publisher whose ``publish`` first waits until a subscription matched it.

    The controller's trajectory subscription is volatile (docs/interface.md):
    what is published before the match is never delivered.
    """

    def __init__(self, publisher, timeout=10.0):
        self.publisher = publisher
        self.timeout = timeout

    def publish(self, msg):
        """Wait for a matched subscription, then publish ``msg``."""
        wait_for(lambda: self.publisher.get_subscription_count() > 0, self.timeout,
                 f'a subscription on {self.publisher.topic_name}')
        self.publisher.publish(msg)

    def __getattr__(self, name):
        return getattr(self.publisher, name)


class Collector:
    """Subscription callback that keeps every message with its arrival time."""

    def __init__(self):
        self.messages = []
        self._lock = threading.Lock()

    def __call__(self, msg):
        with self._lock:
            self.messages.append((time.monotonic(), msg))

    def __len__(self):
        with self._lock:
            return len(self.messages)

    def last(self):
        with self._lock:
            return self.messages[-1][1] if self.messages else None

    def all(self):
        with self._lock:
            return [m for _, m in self.messages]

    def clear(self):
        with self._lock:
            self.messages.clear()


class NodeProcess:
    """An executable of the package run as a child process."""

    def __init__(self, module, args=(), ros_args=(), env=None, log_path=None, prefix=()):
        # prefix: e.g. ip netns exec NS (it execs: the pid and the signals are the node's)
        cmd = [*prefix, sys.executable, '-m', module, *args]
        if ros_args:
            cmd += ['--ros-args', *ros_args]
        self.cmd = cmd
        full_env = dict(os.environ)
        full_env.update(env or {})
        full_env.setdefault('PYTHONUNBUFFERED', '1')
        self._log = open(log_path, 'wb') if log_path else subprocess.DEVNULL
        self.proc = subprocess.Popen(cmd, env=full_env, stdout=self._log,
                                     stderr=subprocess.STDOUT)

    def alive(self):
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        """Send ``sig``; after ``timeout`` kill. Return the exit code."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5.0)
        if hasattr(self._log, 'close'):
            self._log.close()
        return self.proc.returncode

    def kill(self):
        return self.stop(sig=signal.SIGKILL, timeout=5.0)
