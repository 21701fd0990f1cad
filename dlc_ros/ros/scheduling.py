"""
Linux scheduling class of a process (``--scheduling`` of the recorder, the benchmark's levers).

Set before ``rclpy.init``: the DDS threads created by the middleware
inherit the class of the thread that creates them, so the whole process
(executor, DDS receive and event threads, the MCAP writer) runs in it.

- ``other``: the default time-sharing class;
- ``batch`` (SCHED_BATCH): the same CPU share as ``other``, but a waking
  thread does not preempt a running one; for a latency-tolerant process
  (the recorder: reliable outputs with a 1000-message history, batched
  writes) next to the control loop on few cores (docs/realtime.md);
- ``idle`` (SCHED_IDLE): runs only when nothing else wants the CPU; can
  starve under load (a recorder could then fall 1000 messages behind and
  lose some), so not a default;
- ``fifo:N`` (SCHED_FIFO, priority N in 1..99): real-time, preempts every
  time-sharing thread; needs CAP_SYS_NICE (root, or an rtprio limit).
"""

import contextlib
import os

CLASSES = ('other', 'batch', 'idle')


def parse(text):
    """Return (policy, priority) for 'other', 'batch', 'idle' or 'fifo:N'; ValueError if bad."""
    text = str(text).strip().lower()
    if text in CLASSES:
        return text, 0
    kind, sep, prio = text.partition(':')
    if kind == 'fifo' and sep and prio.isdigit() and 1 <= int(prio) <= 99:
        return 'fifo', int(prio)
    raise ValueError(f'scheduling {text!r}: expected one of {", ".join(CLASSES)} or fifo:N '
                     '(N in 1..99)')


def apply(text, pid=0):
    """
    Put process ``pid`` (0: the calling thread) in the class ``text``; return '' or why not.

    Never raises for a refused change (no permission, not Linux): the
    caller logs the reason and runs on in the class it has.
    """
    policy, prio = parse(text)
    if not hasattr(os, 'sched_setscheduler'):
        return 'os.sched_setscheduler is not available on this platform'
    const = {'other': os.SCHED_OTHER, 'batch': os.SCHED_BATCH, 'idle': os.SCHED_IDLE,
             'fifo': os.SCHED_FIFO}[policy]
    try:
        os.sched_setscheduler(pid, const, os.sched_param(prio))
    except OSError as exc:
        return f'cannot set scheduling {text}: {exc}'
    return ''


@contextlib.contextmanager
def within(text):
    """
    Run the block with the calling thread in class ``text`` ('' = unchanged), then restore it.

    Threads and processes started in the block inherit the class (the
    benchmark's probe, its DDS threads and the nodes it starts).  Raises
    RuntimeError when the class cannot be set.
    """
    if not text:
        yield
        return
    before = os.sched_getscheduler(0), os.sched_getparam(0)
    refused = apply(text)
    if refused:
        raise RuntimeError(refused)
    try:
        yield
    finally:
        os.sched_setscheduler(0, before[0], before[1])
