"""Executors: block in one Cyclone WaitSet, then run every ready callback in this thread.

The wait set holds a ReadCondition per subscription, service and client (a service
takes requests, a client responses, the same way) and one GuardCondition used to
wake the executor (new entities, timer resets, guard triggers, shutdown from another
thread or a signal); the wait timeout is the nearest timer deadline. After a wake-up
all due timers and all samples of the readers the wait reported triggered are taken at
once and queued, so a burst costs one wait, not one per message. ``spin_once`` still
runs one queued callback per call, as rclpy does; ``spin`` drains the queue. Only
triggered readers are taken (``raw_io.wait_triggered``): an empty take costs as much as
a full one, and every node has a dozen readers (its topics, the six parameter services
and ``~/get_type_description``) of which a control-loop wake-up fills one or two.

Callback groups (``callback_groups``) are honoured as rclpy does. The single-threaded
hot path (the 500 Hz control loop) calls a queued callback directly: one thread runs
one callback at a time, so the built-in groups cannot be violated there unless a
coroutine callback is suspended while holding a mutually exclusive group, or a node
uses a custom group; only then ("gated") does each callback ask its group first, and
a refused callback waits until the group is released. ``MultiThreadedExecutor`` runs
callbacks in a thread pool, always through the groups. A callback that returns a
coroutine (``async def``) becomes a ``Task`` resumed when the future it awaits is done.

Size: one module because it is one executor: ``SingleThreadedExecutor`` and
``MultiThreadedExecutor`` are thin subclasses of ``Executor``, whose wait set, timers,
callback-group gating and coroutine tasks share one ready queue and one lock; a split
would cut across that state.
"""

from __future__ import annotations

import inspect
import os
import sys
import threading
import time
import warnings
import weakref
from collections import deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import partial
from typing import Any

from cyclonedds.core import DDSException, GuardCondition, WaitSet
from cyclonedds.internal import dds_infinity

from .callback_groups import BUILTIN_GROUPS, ReentrantCallbackGroup
from .callback_task import Task
from .context import Context, NotInitializedException, delete_entity, get_default_context
from .entities import Timer
from .raw_io import TriggerList, wait_triggered
from .signals import deferred as _deferred_handlers
from .signals import inside_callback as _in_callback
from .signals import run_deferred

_NEVER = 2**63
# a wait can return a little before its timeout: timers are asked from this much before
# the soonest hint (asking early costs one call per timer, as without the skip)
_EARLY_WAKE_NS = 200_000


def _intra_poll_ns() -> int:
    """Intra-process samples refill the ready queue as fast as it runs (a composed
    lockstep loop never empties it): DDS readers, timers and guards then get a
    zero-timeout wait this often. Not more often than every two GIL switch intervals:
    the wait releases the GIL, which wakes a thread waiting for it, and CPython makes
    the holder hand it over only to a thread that waited a whole interval without
    such a wake-up -- a release every 1 ms starved every other Python thread of this
    process (seen: a threading.Timer 2.5 s late; 10 ms: on time)."""
    return int(max(2.0 * sys.getswitchinterval(), 0.001) * 1e9)

__all__ = [
    "ConditionReachedException",
    "Executor",
    "ExternalShutdownException",
    "ShutdownException",
    "SingleThreadedExecutor",
    "MultiThreadedExecutor",
    "TimeoutException",
]


def _run_whole(call: Callable[[], Any]) -> Any:
    """``call()`` with signals waiting until it returns (as the spin loop runs callbacks)."""
    _in_callback.depth += 1
    try:
        return call()
    finally:
        _in_callback.depth -= 1
        if _deferred_handlers:
            run_deferred()


class ExternalShutdownException(Exception):
    """The context was shut down (``rclpy.shutdown()``, SIGINT/SIGTERM) while spinning."""


class ShutdownException(Exception):
    """The executor itself was shut down."""


class TimeoutException(Exception):
    """``wait_for_ready_callbacks`` found no work within its timeout."""


class ConditionReachedException(Exception):
    """``wait_for_ready_callbacks``' condition became true."""



def _entity_of(fn: Any) -> Any:
    """The timer, subscription, service, client or guard a queued callback belongs to
    (None for a task)."""
    if type(fn) is partial:
        fn = fn.func
    return getattr(fn, "__self__", None)


class Executor:
    """Runs the callbacks of its nodes in the thread that spins it."""

    def __init__(self, *, context: Context | None = None) -> None:
        self._context = get_default_context() if context is None else context
        self._nodes: list[Any] = []
        self._lock = threading.RLock()
        self._ready: deque[Callable[[], Any]] = deque()
        self._is_shutdown = False
        self._waitset: WaitSet | None = None
        self._wake_gc: GuardCondition | None = None
        self._attached: dict[int, Any] = {}
        self._dirty = True
        self._spin_thread: int | None = None
        self._subs: list[Any] = []  # subscriptions and clients: taken at every wake-up
        self._servers: list[Any] = []  # service servers: taken after the guards
        self._triggers: TriggerList | None = None  # rebuilt by _sync
        self._reader_order: dict[int, tuple[int, Any]] = {}
        self._timers: list[Any] = []
        # monotonic ns before which no timer can be due (from the last wait's hints): a
        # wake-up for a message then skips asking every timer (the lockstep case)
        self._timers_due_ns = 0
        self._guards: list[Any] = []
        self._session: Any = None
        # callback groups and tasks (see the module docstring)
        self._deferred: list[Callable[[], Any]] = []  # refused by their group, for now
        self._holding: set[Task] = set()  # suspended tasks holding an exclusive group
        self._polling: list[Task] = []  # suspended on an awaitable we cannot watch
        self._custom_groups = False
        self._gated = False
        self._intra_fed = False  # intra-process samples come straight to the ready queue
        self._poll_due_ns = 0  # with them: when DDS and timers are looked at next
        self._poll_every_ns = _intra_poll_ns()
        me = weakref.ref(self)

        def on_shutdown() -> None:
            executor = me()
            if executor is not None:
                executor.wake(force=True)

        self._on_context_shutdown = on_shutdown

    @property
    def context(self) -> Context:
        return self._context

    # ------------------------------------------------------------------ nodes
    def add_node(self, node: Any) -> bool:
        with self._lock:
            if node in self._nodes:
                return False
            for other in list(node._executors):
                other.remove_node(node)
            self._nodes.append(node)
            node._executors.add(self)
            self._dirty = True
        self.wake()
        return True

    def remove_node(self, node: Any) -> None:
        with self._lock:
            if node in self._nodes:
                self._nodes.remove(node)
                node._executors.discard(self)
                self._dirty = True
                for sub in node._subscriptions:
                    if sub._intra_queue is not None:
                        sub.unschedule_intra(self)
        self.wake()

    def get_nodes(self) -> list[Any]:
        with self._lock:
            return list(self._nodes)

    def _entities_changed(self) -> None:
        self._dirty = True
        self.wake()

    def _detach(self, subscription: Any) -> None:
        """Detach a subscription's condition before its reader is deleted."""
        with self._lock:
            cond = self._attached.pop(id(subscription.read_condition), None)
            if cond is not None and self._waitset is not None:
                try:
                    self._waitset.detach(cond)
                except DDSException:
                    pass
            self._dirty = True

    def _feed(self, fn: Callable[[], Any]) -> None:
        """Queue an intra-process subscription's next sample (from any thread)."""
        self._intra_fed = True
        self._ready.append(fn)
        self.wake()

    def _poll_due(self) -> bool:
        return self._intra_fed and time.monotonic_ns() >= self._poll_due_ns

    def wake(self, force: bool = False) -> None:
        """Make a blocked wait return (a no-op from the spinning thread itself)."""
        gc = self._wake_gc
        if gc is None:
            return
        if not force and threading.get_ident() == self._spin_thread:
            return
        try:
            gc.set(True)
        except DDSException:
            pass

    # ------------------------------------------------------------------ lifecycle
    def shutdown(self, timeout_sec: float | None = None) -> bool:
        self._is_shutdown = True
        self.wake(force=True)
        with self._lock:
            for node in list(self._nodes):
                self.remove_node(node)
            self._ready.clear()
            if self._waitset is not None:
                for cond in list(self._attached.values()):
                    try:
                        self._waitset.detach(cond)
                    except DDSException:
                        pass
                self._attached.clear()
                delete_entity(self._waitset)
                delete_entity(self._wake_gc)
                self._waitset = self._wake_gc = None
        self._context.remove_on_shutdown(self._on_context_shutdown)
        return True

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.shutdown()

    # ------------------------------------------------------------------ spinning
    def _custom_spin_once(self) -> bool:
        """A subclass written for rclpy overrides ``spin_once`` (the only method rclpy
        requires of a custom executor): ``spin`` must then go through it."""
        return type(self).spin_once is not Executor.spin_once

    def spin(self) -> None:
        if self._custom_spin_once():
            while self._context.ok() and not self._is_shutdown:
                self.spin_once()
            return
        while self._context.ok() and not self._is_shutdown:
            self._spin_once_impl(None, drain=True)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once_impl(timeout_sec, drain=False)

    def spin_until_future_complete(self, future: Any, timeout_sec: float | None = None) -> None:
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        if not future.done():
            future.add_done_callback(lambda _: self.wake())  # completed by another thread
        step = self.spin_once if self._custom_spin_once() else partial(
            self._spin_once_impl, drain=False)
        while self._context.ok() and not self._is_shutdown and not future.done():
            left = None if end is None else max(0.0, end - time.monotonic())
            step(left)
            if end is not None and time.monotonic() >= end:
                return

    def spin_once_until_future_complete(
        self, future: Any, timeout_sec: float | None = None
    ) -> None:
        if not future.done():
            future.add_done_callback(lambda _: self.wake())
            self.spin_once(timeout_sec)

    def create_task(self, callback: Callable[..., Any], *args: Any, **kwargs: Any) -> Task:
        """Run ``callback`` (a function or coroutine) in this executor; returns its Task."""
        task = Task(callback, args, kwargs, executor=self)
        self._ready.append(partial(self._resume_task, task))
        self.wake()
        return task

    def _resume_task(self, task: Task) -> None:  # (from the ready queue: run whole)
        """Run or resume ``task``; its exception (if it ends with one) propagates."""
        task()
        if task.done() and task.exception() is not None:
            raise task.exception()

    def _spin_once_impl(self, timeout_sec: float | None, drain: bool) -> None:
        self._spin_thread = threading.get_ident()
        if self._polling:
            self._resume_polling()
        if not self._ready:
            self._wait_for_work(timeout_sec)
        elif self._poll_due():
            self._wait_for_work(0.0)
        if self._gated:
            self._run_gated(drain)
            return
        ready = self._ready
        while ready:
            fn = ready.popleft()
            _in_callback.depth += 1  # as _run_whole, inline on the hot path
            try:
                result = fn()
            finally:
                _in_callback.depth -= 1
                if _deferred_handlers:
                    run_deferred()
            if result is not None and inspect.iscoroutine(result):
                self._start_coroutine(fn, result)
                if drain and self._gated:
                    self._run_gated(drain)
                    return
            if not drain or self._poll_due():
                return

    # ------------------------------------------------------------------ groups and tasks
    def _group_of(self, entity: Any) -> Any:
        return None if entity is None else getattr(entity, "callback_group", None)

    def _next_runnable(self) -> tuple[Callable[[], Any], Any, Any] | None:
        """Pop the first queued callback its group lets run now (its group has then
        granted ``beginning_execution``); refused ones are deferred."""
        with self._lock:
            ready = self._ready
            while ready:
                fn = ready.popleft()
                entity = _entity_of(fn)
                group = self._group_of(entity)
                if group is None or (group.can_execute(entity)
                                     and group.beginning_execution(entity)):
                    return fn, entity, group
                if isinstance(entity, Timer) and any(
                        _entity_of(d) is entity for d in self._deferred):
                    continue  # a timer waiting for its group is called once (as rcl)
                self._deferred.append(fn)
        return None

    def _requeue_deferred(self) -> None:
        with self._lock:
            if self._deferred:
                self._ready.extendleft(reversed(self._deferred))
                self._deferred.clear()

    def _task_for(self, fn: Callable[[], Any], entity: Any, group: Any) -> Task:
        return Task(fn, executor=self, entity=entity, group=group)

    def _run_gated(self, drain: bool) -> None:
        """The single-threaded loop when groups must be asked (see the module docstring)."""
        while True:
            found = self._next_runnable()
            if found is None:
                return
            task = self._task_for(*found)
            _run_whole(task)
            if self._custom_groups:
                self._requeue_deferred()  # a custom group may allow more now
            if task.done() and task.exception() is not None:
                raise task.exception()
            if not drain:
                return

    def _start_coroutine(self, fn: Callable[[], Any], coro: Any) -> None:
        """A callback returned a coroutine (hot path): run it as a task holding the group."""
        entity = _entity_of(fn)
        group = self._group_of(entity)
        if group is not None and not group.beginning_execution(entity):
            group = None  # cannot happen with built-in groups when not gated
        task = Task(coro, executor=self, entity=entity, group=group)
        _run_whole(task)
        if task.done() and task.exception() is not None:
            raise task.exception()

    def _task_suspended(self, task: Task, future: Any) -> None:
        """A task awaits ``future``: resume it when the future is done."""
        group = task._group
        if group is not None and not isinstance(group, ReentrantCallbackGroup):
            with self._lock:
                if task not in self._holding:
                    self._holding.add(task)
                    self._gated = True
        if future is None:
            self._polling.append(task)
            return
        me = weakref.ref(self)

        def resume(_: Any) -> None:
            executor = me()
            if executor is not None and not executor._is_shutdown:
                executor._ready.append(partial(executor._resume_task, task))
                executor.wake()

        future.add_done_callback(resume)

    def _resume_polling(self) -> None:
        polling, self._polling = self._polling, []
        self._ready.extend(partial(self._resume_task, task) for task in polling)

    def _task_finished(self, task: Task) -> None:
        with self._lock:
            if task in self._holding:
                self._holding.discard(task)
                self._update_gated()
        if self._deferred:
            self._requeue_deferred()
            self.wake()

    def _update_gated(self) -> None:
        self._gated = self._custom_groups or bool(self._holding)

    def wait_for_ready_callbacks(
        self, timeout_sec: float | None = None, nodes: Any = None,
        condition: Callable[[], bool] | None = None,
    ) -> tuple[Task, Any, Any]:
        """rclpy's: wait for the next callback its group lets run and return it as
        ``(handler, entity, node)``; calling ``handler()`` (in any thread) runs it."""
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        waited = False
        while True:
            if self._is_shutdown:
                raise ShutdownException()
            if condition is not None and condition():
                raise ConditionReachedException()
            self._spin_thread = threading.get_ident()
            if self._polling:
                self._resume_polling()
            if self._poll_due():
                self._wait_for_work(0.0)
            found = self._next_runnable()
            if found is not None:
                task = self._task_for(*found)
                return task, found[1], getattr(found[1], "_node", None)
            left = None if end is None else end - time.monotonic()
            if left is not None and left <= 0 and waited:
                raise TimeoutException()
            self._wait_for_work(None if left is None else max(left, 0.0))
            waited = True

    def _ensure_waitset(self) -> None:
        if self._waitset is not None and self._context._session is self._session:
            return  # the usual case, without the context's lock (a shutdown: ok() says)
        session = self._context.session
        # Under the lock that shutdown() takes: the signal watcher thread may shut the
        # executor down meanwhile (seen in CI: shutdown() cleared the wait set between
        # its creation and the attach), and a wait set made after it must not be kept.
        with self._lock:
            if self._is_shutdown or not (self._waitset is None or session is not self._session):
                return
            # first spin, or the context was shut down and initialized again
            waitset = WaitSet(session.participant)
            wake = GuardCondition(session.participant)
            waitset.attach(wake)
            self._session = session
            self._attached.clear()
            self._triggers = None  # until _sync has seen the new wait set
            self._waitset, self._wake_gc = waitset, wake
            self._dirty = True
            self._context.on_shutdown(self._on_context_shutdown)

    def _sync(self) -> None:
        """Attach/detach ReadConditions to match the nodes' subscriptions."""
        # A signal handler may shut the executor down between any two lines here (the
        # same thread re-enters the lock): the wait set is held locally, so a deleted
        # one raises DDSException, which _wait_for_work treats as the shutdown it is.
        ws = self._waitset
        if ws is None or self._is_shutdown:
            return
        with self._lock:
            self._dirty = False
            subs, servers, timers, guards = [], [], [], []
            for node in self._nodes:
                subs.extend(node._subscriptions)
                servers.extend(node._services)
                subs.extend(node._clients)
                timers.extend(node._timers)
                guards.extend(node._guards)
            self._custom_groups = any(
                type(getattr(e, "callback_group", None)) not in BUILTIN_GROUPS
                for e in (*subs, *servers, *timers, *guards)
                if getattr(e, "callback_group", None)
            )
            self._update_gated()
            subs = [s for s in subs if not getattr(s, "on_demand", False)]  # node-read
            wanted = {id(s.read_condition): s.read_condition for s in (*subs, *servers)}
            for key in list(self._attached):
                if key not in wanted:
                    try:
                        ws.detach(self._attached.pop(key))
                    except DDSException:
                        pass
            for key, cond in wanted.items():
                if key not in self._attached:
                    ws.attach(cond)
                    self._attached[key] = cond
            self._subs, self._servers = subs, servers
            for sub in subs:  # intra-process samples that came before this executor
                if getattr(sub, "_intra_queue", None):
                    sub.schedule_intra(self)
            self._timers, self._guards = timers, guards
            self._triggers = TriggerList(ws)
            #: id(read condition) -> (position, reader): subscriptions and clients first
            self._reader_order = {id(r.read_condition): (i, r)
                                  for i, r in enumerate((*subs, *servers))}

    def _timeout_ns(self, timeout_sec: float | None) -> int:
        if timeout_sec is None or timeout_sec < 0:
            timeout = dds_infinity
        else:
            timeout = int(timeout_sec * 1e9)
        soonest = None  # the first timer due
        latest = timeout  # how long the wait may last: the first timer due plus its slack
        for timer in self._timers:
            due = timer.wait_hint_ns()
            if due is not None:
                if soonest is None or due < soonest:
                    soonest = due
                if due + timer.slack_ns < latest:
                    latest = due + timer.slack_ns
        if soonest is None:
            self._timers_due_ns = _NEVER
        else:
            timeout = latest
            self._timers_due_ns = time.monotonic_ns() + soonest - _EARLY_WAKE_NS
        for guard in self._guards:
            if guard._triggered:
                timeout = 0
        return max(timeout, 0)

    def _wait_for_work(self, timeout_sec: float | None) -> None:
        ctx = self._context
        if self._is_shutdown:
            return
        if self._intra_fed:
            self._poll_due_ns = time.monotonic_ns() + self._poll_every_ns
        if not ctx.ok():
            raise ExternalShutdownException()
        try:
            self._ensure_waitset()
            ws, wake = self._waitset, self._wake_gc  # held locally: see _sync
            if self._dirty:
                self._sync()
            if self._is_shutdown or ws is None:  # shut down (by another thread) meanwhile
                return
            triggers = self._triggers
            timeout = self._timeout_ns(timeout_sec)
            if triggers is None:
                ws.wait(timeout)
                triggered = None
            else:
                found = wait_triggered(ws, timeout, triggers)
                triggered = None if found is None else set(map(id, found))
            if self._is_shutdown:
                return
            if not ctx.ok():
                raise ExternalShutdownException()
            if triggered is None or id(wake) in triggered:
                wake.take()
        except (DDSException, NotInitializedException):
            if self._is_shutdown:
                return
            if not ctx.ok():  # shut down (maybe torn down) while we were waiting
                raise ExternalShutdownException() from None
            raise
        self._collect(triggered)

    def _collect(self, triggered: set[int] | None) -> None:
        """Queue every due timer, every sample of the readers whose conditions triggered
        (``id`` of each; None: look at every reader) and every triggered guard."""
        ready = self._ready
        if time.monotonic_ns() >= self._timers_due_ns:
            for timer in self._timers:
                if timer.take_if_due():
                    ready.append(timer.execute)
        if triggered is None:
            subs, servers = self._subs, self._servers
        else:  # the triggered readers, in the order of the nodes' readers
            hits = sorted(filter(None, map(self._reader_order.get, triggered)))
            first_server = len(self._subs)
            if not hits or hits[-1][0] < first_server:  # no service traffic (the usual case)
                subs, servers = [r for _, r in hits], []
            else:
                subs = [r for i, r in hits if i < first_server]
                servers = [r for i, r in hits if i >= first_server]
        self._take(subs)
        for guard in self._guards:
            if guard.take():
                ready.append(guard.execute)
        self._take(servers)

    def _take(self, readers: list[Any]) -> None:
        ready = self._ready
        for reader in readers:
            if reader._destroyed:
                continue
            for data, info in reader.take_all():
                ready.append(partial(reader.dispatch, data, info))


class SingleThreadedExecutor(Executor):
    """Runs callbacks in the thread that calls spin."""


class MultiThreadedExecutor(Executor):
    """Runs callbacks in a pool of ``num_threads`` threads, as rclpy's, respecting the
    callback groups: the spinning thread waits and hands each callback its group allows
    to the pool; one refused waits until the group is free again. An exception raised
    by a callback is raised again in the spinning thread. (The project's control loop
    uses the SingleThreadedExecutor: rclpy's multi-threaded one is known to stall at
    500 Hz, rclpy issue 1223.)
    """

    def __init__(self, num_threads: int | None = None, *, context: Context | None = None) -> None:
        super().__init__(context=context)
        if num_threads is None:
            if hasattr(os, "sched_getaffinity"):
                num_threads = len(os.sched_getaffinity(0))
            else:  # pragma: no cover - not Linux
                num_threads = os.cpu_count()
            num_threads = num_threads or 2
        if num_threads == 1:
            warnings.warn("MultiThreadedExecutor is used with a single thread.\n"
                          "Use the SingleThreadedExecutor instead.", stacklevel=2)
        self._pool = ThreadPoolExecutor(num_threads, thread_name_prefix="nh_executor")
        self._inflight = 0
        self._idle = threading.Condition(threading.Lock())
        self._errors: deque[BaseException] = deque()

    def _spin_once_impl(self, timeout_sec: float | None, drain: bool) -> None:
        self._spin_thread = threading.get_ident()
        if self._errors:
            raise self._errors.popleft()
        if self._polling:
            self._resume_polling()
        if not self._ready:
            self._wait_for_work(timeout_sec)
        elif self._poll_due():
            self._wait_for_work(0.0)
        while not self._is_shutdown:
            found = self._next_runnable()
            if found is None:
                return
            task = self._task_for(*found)
            with self._idle:
                self._inflight += 1
            try:
                self._pool.submit(self._work, task)
            except RuntimeError:  # the pool was shut down meanwhile
                with self._idle:
                    self._inflight -= 1
                if found[2] is not None:
                    found[2].ending_execution(found[1])
                return
            if not drain or self._poll_due():
                return

    def _work(self, task: Task) -> None:
        try:
            task()
            if task.done() and task.exception() is not None:
                self._errors.append(task.exception())
        finally:
            with self._idle:
                self._inflight -= 1
                self._idle.notify_all()
            self._requeue_deferred()
            self.wake()

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """Stop; wait (``timeout_sec``, None = forever) for running callbacks to end."""
        self._is_shutdown = True
        self.wake(force=True)
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        finished = True
        with self._idle:
            while self._inflight and threading.get_ident() not in self._worker_idents():
                left = None if end is None else end - time.monotonic()
                if left is not None and left <= 0:
                    finished = False
                    break
                self._idle.wait(left)
        self._pool.shutdown(wait=False)
        super().shutdown(timeout_sec)
        return finished

    def _worker_idents(self) -> set[int]:
        return {t.ident for t in getattr(self._pool, "_threads", ()) if t.ident is not None}


_global_executor: Executor | None = None
_global_lock = threading.Lock()


def get_global_executor() -> Executor:
    """The executor behind rclpy.spin(node); shut down with the default context (as rclpy)."""
    global _global_executor
    with _global_lock:
        if _global_executor is None or _global_executor._is_shutdown:
            executor = _global_executor = SingleThreadedExecutor()

            def reset() -> None:
                global _global_executor
                executor.shutdown()
                with _global_lock:
                    if _global_executor is executor:
                        _global_executor = None

            get_default_context().on_shutdown(reset)
        return _global_executor
