"""
Child processes of the experiment: the package's nodes run as ``python -m module``.

Each child writes stdout and stderr to its own log file.  :class:`Children`
starts them in order, tells which one died, and stops them in reverse order
of importance with SIGINT (the nodes then command zero velocity and the
recorder finishes its file), escalating to SIGTERM and SIGKILL after
timeouts, so no process is left behind.
"""

import os
import signal
import subprocess
import sys
import time

from dlc_ros.resources import IMPORT_ROOT


class ChildError(RuntimeError):
    """A child process failed to start or exited while it should be running."""


def child_env():
    """Return the children's environment (this one, these packages importable, unbuffered)."""
    env = dict(os.environ)
    path = env.get('PYTHONPATH', '')
    if IMPORT_ROOT not in path.split(os.pathsep):
        env['PYTHONPATH'] = IMPORT_ROOT + (os.pathsep + path if path else '')
    env['PYTHONUNBUFFERED'] = '1'
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return env


def tail(path, lines=8):
    """Return the last ``lines`` lines of a log file (empty string if unreadable)."""
    try:
        with open(path, encoding='utf-8', errors='replace') as stream:
            return ''.join(stream.readlines()[-lines:])
    except OSError:
        return ''


class Child:
    """One ``python -m module args... --ros-args ros_args...`` process with a log file."""

    def __init__(self, name, module, args=(), ros_args=(), log_dir='.', prefix=()):
        self.name = name
        # prefix: e.g. ip netns exec NS (it execs, so the pid and signals are the node's)
        self.cmd = [*prefix, sys.executable, '-m', module, *args]
        if ros_args:
            self.cmd += ['--ros-args', *ros_args]
        self.log_path = os.path.join(log_dir, f'{name}.log')
        self.proc = None

    def start(self, env):
        """Start the process (stdout and stderr to the log file)."""
        with open(self.log_path, 'w', encoding='utf-8') as log:
            log.write('$ ' + ' '.join(self.cmd) + '\n')
            log.flush()
            self.proc = subprocess.Popen(self.cmd, stdout=log, stderr=subprocess.STDOUT,
                                         stdin=subprocess.DEVNULL, env=env)

    @property
    def returncode(self):
        """Return the exit code, or None while running (or never started)."""
        return None if self.proc is None else self.proc.poll()

    def stop(self, timeout=10.0):
        """SIGINT, then SIGTERM, then SIGKILL; return the exit code."""
        if self.proc is None:
            return None
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 5.0),
                          (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            try:
                self.proc.send_signal(sig)
            except ProcessLookupError:
                break
            try:
                self.proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        return self.proc.poll()


class Children:
    """The experiment's children, started in order and stopped in a given order."""

    def __init__(self, log_dir):
        self.log_dir = log_dir
        os.makedirs(log_dir, exist_ok=True)
        self.env = child_env()
        self.items = {}

    def start(self, name, module, args=(), ros_args=(), prefix=()):
        """Start a child called ``name`` (command ``prefix`` first, if any); return it."""
        child = Child(name, module, args, ros_args, self.log_dir, prefix)
        child.start(self.env)
        self.items[name] = child
        return child

    def check(self):
        """Raise ChildError naming the first child that has exited (with its log tail)."""
        for child in self.items.values():
            code = child.returncode
            if code is not None:
                raise ChildError(f'{child.name} exited with code {code} (log '
                                 f'{child.log_path}):\n{tail(child.log_path)}')

    def stop(self, order, timeouts=None):
        """
        Stop the children named in ``order`` first, then the rest; return exit codes.

        ``timeouts``: {name: s to wait after SIGINT} for children that need
        longer than the default to finish (Child.stop).
        """
        names = [n for n in order if n in self.items]
        names += [n for n in self.items if n not in names]
        codes = {}
        for name in names:
            wait = (timeouts or {}).get(name)
            codes[name] = (self.items[name].stop() if wait is None
                           else self.items[name].stop(timeout=wait))
        return codes


def wait_until(pred, timeout, what, children=None, period=0.05):
    """Poll ``pred`` until true; raise ChildError on timeout or when a child dies."""
    deadline = time.monotonic() + timeout
    while not pred():
        if children is not None:
            children.check()
        if time.monotonic() > deadline:
            raise ChildError(f'timed out after {timeout:g} s waiting for {what}')
        time.sleep(period)
