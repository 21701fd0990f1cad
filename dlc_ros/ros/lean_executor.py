"""
A single-threaded rclpy executor that runs every ready callback of one wait (``--executor lean``).

rclpy's SingleThreadedExecutor rebuilds the wait set from scratch for each
callback (an ExitStack over every handle, a new rcl wait set, one generator
per wait) and triggers its own guard condition twice per callback, so every
message costs two or three wait-set builds; on the controller (3
subscriptions, 12 services, 3 timers and 26 QoS-event handlers) one idle
spin took ~300 us of CPU, against ~60 us here (docs/realtime.md).  This
executor:

- keeps the list of entities (and one rcl wait set sized for them) until a
  node adds or removes an entity (rclpy then wakes the executor's guard
  condition, the signal to rebuild);
- after one wait, runs every ready callback of that wait (subscriptions
  first, in the nodes' creation order, then timers, services, clients,
  guard conditions, QoS events), one message per subscription per wait (a
  deeper queue is ready again at the next wait at once);
- looks at the QoS events (incompatible QoS, deadline, liveliness: they
  stay pending until taken) every EVENT_POLL_PERIOD s instead of on every
  wait: each event handler costs Python calls per wait, and a node has two
  per publisher and subscription;
- waits on the services (a node has six of rclpy's parameter services
  besides its own) only every SERVICE_POLL_PERIOD s: a request waits at
  most that long (a wait without them is cut short at the next look), and
  the waits of the control loop skip their handles;
- with ``drain`` (the recorder), takes every queued message of a ready
  subscription in that wait: one wake-up for a batch;
- calls plain subscription and timer callbacks directly; services,
  clients, guard conditions, QoS events and coroutine callbacks go through
  rclpy's Task, as in the stock executor, so futures (``call_async``,
  ``spin_until_future_complete``) behave the same.

It is single-threaded: callback groups need no bookkeeping (nothing runs in
parallel).  An exception in a callback is raised from :meth:`spin_once`, as
the stock executor does; the callbacks after it in that wait run at the
next one (what was not taken is still ready).
"""

import inspect
import time

from rclpy.event_handler import EventHandler
from rclpy.executors import (Executor, ExternalShutdownException, ShutdownException,
                             TimeoutObject)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.task import Task
from rclpy.utilities import timeout_sec_to_nsec

_MESSAGE_ONLY = Subscription.CallbackType.MessageOnly
#: s between two looks at the QoS events (they stay pending until taken)
EVENT_POLL_PERIOD = 0.1
#: s between two waits that include the services (a request waits at most this long)
SERVICE_POLL_PERIOD = 0.01
#: most messages taken from one subscription in one wait with ``drain``
DRAIN_LIMIT = 1000


class _Entities:
    """The entities of the executor's nodes, and a wait set sized for them."""

    def __init__(self, executor, nodes):
        self.subs = [(s.handle.pointer, s) for n in nodes for s in n.subscriptions]
        self.timers = [(t.handle.pointer, t) for n in nodes for t in n.timers]
        self.services = [(s.handle.pointer, s) for n in nodes for s in n.services]
        self.clients = [(c.handle.pointer, c) for n in nodes for c in n.clients]
        self.guards = [(g.handle.pointer, g) for n in nodes for g in n.guards]
        waitables = [w for n in nodes for w in n.waitables]
        # QoS events (incompatible QoS, deadline, liveliness) persist until taken: polled
        self.events = [w for w in waitables if isinstance(w, EventHandler)]
        self.waitables = [w for w in waitables if not isinstance(w, EventHandler)]
        counts = [0] * 6  # subscriptions, guards, timers, clients, services, events
        for w in waitables:
            c = w.get_num_entities()
            for i, n in enumerate((c.num_subscriptions, c.num_guard_conditions, c.num_timers,
                                   c.num_clients, c.num_services, c.num_events)):
                counts[i] += n
        self.own_guards = [executor._guard, executor._sigint_gc]
        self.wait_set = _rclpy.WaitSet(
            len(self.subs) + counts[0], len(self.guards) + 2 + counts[1],
            len(self.timers) + counts[2], len(self.clients) + counts[3],
            len(self.services) + counts[4], counts[5], executor.context.handle)
        # what the wait holds in use (not destroyed during it); the services only when
        # they are waited on
        self.handles = ([e.handle for _, e in self.subs + self.timers + self.clients
                         + self.guards]
                        + [g.handle for g in self.own_guards] + [executor.context.handle])
        self.sub_handles = [s.handle for _, s in self.subs]
        self.timer_handles = [t.handle for _, t in self.timers]
        self.service_handles = [s.handle for _, s in self.services]
        self.client_handles = [c.handle for _, c in self.clients]
        self.guard_handles = [g.handle for _, g in self.guards] + [
            g.handle for g in self.own_guards]
        self.own_guard = executor._guard.handle.pointer


class LeanExecutor(Executor):
    """Single-threaded executor: one cached wait set, every ready callback per wait."""

    def __init__(self, *, context=None, drain=False, service_poll=SERVICE_POLL_PERIOD):
        super().__init__(context=context)
        #: take every queued message of a ready subscription per wait (a recorder), not one
        self.drain = drain
        #: s between two waits on the services (0: every wait)
        self.service_poll = service_poll
        self._entities = None
        self._next_event_poll = 0.0
        self._next_service_poll = 0.0

    # -- rclpy Executor API -------------------------------------------------
    def spin_once(self, timeout_sec=None):
        """Wait (at most ``timeout_sec``; forever if None or < 0) and run what is ready."""
        self._spin_once_impl(timeout_sec)

    def spin_once_until_future_complete(self, future, timeout_sec=None):
        """Spin once; wake as soon as ``future`` is done."""
        future.add_done_callback(lambda _: self.wake())
        if future.done():
            return
        self._spin_once_impl(timeout_sec)

    def wake(self):
        """Wake the wait and rebuild the entity list (an entity was added or removed)."""
        self._entities = None
        super().wake()

    def add_node(self, node):
        """Add a node (its entities are waited on from the next wait)."""
        self._entities = None
        return super().add_node(node)

    def remove_node(self, node):
        """Remove a node."""
        self._entities = None
        super().remove_node(node)

    def shutdown(self, timeout_sec=None):
        """Stop and release the wait set."""
        self._entities = None
        return super().shutdown(timeout_sec)

    # -- the loop ------------------------------------------------------------
    def _spin_once_impl(self, timeout_sec):
        if isinstance(timeout_sec, TimeoutObject):
            timeout_sec = timeout_sec.timeout
        if self._is_shutdown:
            return
        if self._run_tasks():
            timeout_sec = 0.0  # a task ran: only collect what is already ready
        try:
            self._wait_and_run(timeout_sec)
        except ShutdownException:
            pass

    def _run_tasks(self):
        """Run (or resume) the pending tasks; return whether any was pending."""
        with self._tasks_lock:
            tasks = [t for t, _, _ in self._tasks]
        if not tasks:
            return False
        for task in tasks:
            if not task.executing() and not task.done():
                task()
        with self._tasks_lock:
            self._tasks = [e for e in self._tasks if not (e[0].done() or e[0].cancelled())]
        for task in tasks:
            if task.done() and task.exception() is not None:
                raise task.exception()
        return True

    def _wait_and_run(self, timeout_sec):
        ent = self._entities
        if ent is None:
            ent = self._entities = _Entities(self, self.get_nodes())
        now = time.monotonic()
        poll = ent.events and now >= self._next_event_poll
        if poll:
            self._next_event_poll = now + EVENT_POLL_PERIOD
            waitables = ent.waitables + ent.events
        else:
            waitables = ent.waitables
            if ent.events:  # wake for the next poll at the latest
                left = self._next_event_poll - now
                if timeout_sec is None or timeout_sec < 0 or timeout_sec > left:
                    timeout_sec = left
        services = ()
        if ent.services:
            if now >= self._next_service_poll:
                self._next_service_poll = now + self.service_poll
                services = ent.service_handles
            else:  # wake for the next look at the services at the latest
                left = self._next_service_poll - now
                if timeout_sec is None or timeout_sec < 0 or timeout_sec > left:
                    timeout_sec = left
        entered = []
        try:
            for h in ent.handles:
                h.__enter__()
                entered.append(h)
            for h in services:
                h.__enter__()
                entered.append(h)
            for w in waitables:
                w.__enter__()
                entered.append(w)
        except Exception:  # noqa: BLE001 - an entity destroyed meanwhile (InvalidHandle)
            self._release(entered)
            self._entities = None
            if not self._context.ok():
                raise ExternalShutdownException()
            return
        try:
            ws = ent.wait_set
            ws.clear_entities()
            for h in ent.sub_handles:
                ws.add_subscription(h)
            for h in ent.timer_handles:
                ws.add_timer(h)
            for h in services:
                ws.add_service(h)
            for h in ent.client_handles:
                ws.add_client(h)
            for h in ent.guard_handles:
                ws.add_guard_condition(h)
            for w in waitables:
                w.add_to_wait_set(ws)
            ws.wait(timeout_sec_to_nsec(timeout_sec))
            if self._is_shutdown:
                raise ShutdownException()
            if not self._context.ok():
                raise ExternalShutdownException()
            subs_ready = ws.get_ready_entities('subscription')
            timers_ready = ws.get_ready_entities('timer') if ent.timers else ()
            services_ready = ws.get_ready_entities('service') if services else ()
            clients_ready = ws.get_ready_entities('client') if ent.clients else ()
            guards_ready = ws.get_ready_entities('guard_condition')
            waitables_ready = [w for w in waitables if w.is_ready(ws)] if waitables else ()
        finally:
            self._release(entered)
        if ent.own_guard in guards_ready:
            self._entities = None  # an entity was added or removed: rebuild next time
        if subs_ready:
            for ptr, s in ent.subs:
                if ptr in subs_ready:
                    self._run_subscription(s)
        if timers_ready:
            for ptr, t in ent.timers:
                if ptr in timers_ready:
                    self._run_timer(t)
        if services_ready:
            for ptr, s in ent.services:
                if ptr in services_ready:
                    self._run_task(self._take_service(s))
        if clients_ready:
            for ptr, c in ent.clients:
                if ptr in clients_ready:
                    self._run_task(self._take_client(c))
        for ptr, g in ent.guards:
            if ptr in guards_ready and g.callback is not None:
                self._run_task(self._take_guard_condition(g))
        for w in waitables_ready:
            self._run_task(self._take_waitable(w))

    @staticmethod
    def _release(entered):
        for h in reversed(entered):
            h.__exit__(None, None, None)

    def _run_subscription(self, sub):
        for _ in range(DRAIN_LIMIT if self.drain else 1):
            try:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
            except Exception:  # noqa: BLE001 - destroyed meanwhile (InvalidHandle)
                self._entities = None
                return
            if taken is None:
                return
            args = (taken[0],) if sub._callback_type is _MESSAGE_ONLY else taken
            self._call(sub.callback, args)

    def _run_timer(self, tmr):
        try:
            with tmr.handle:
                if not tmr.handle.is_timer_ready():
                    return  # a cancelled timer (rcl reports it ready)
                tmr.handle.call_timer()
        except Exception:  # noqa: BLE001 - destroyed meanwhile (InvalidHandle)
            self._entities = None
            return
        self._call(tmr.callback, ())

    def _call(self, callback, args):
        if inspect.iscoroutinefunction(callback):
            self._run_task(lambda: callback(*args))
        else:
            callback(*args)

    def _run_task(self, make_coroutine):
        """Run rclpy's async closure (or a coroutine factory) as a Task; keep it if pending."""
        if make_coroutine is None:
            return

        async def run():
            await make_coroutine()
        task = Task(run, executor=self)
        task()
        if not task.done():
            with self._tasks_lock:
                self._tasks.append((task, None, None))
        elif task.exception() is not None:
            raise task.exception()
