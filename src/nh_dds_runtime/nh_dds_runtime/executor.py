"""Executors: block in one Cyclone WaitSet, then run every ready callback in this thread.

The wait set holds a ReadCondition per subscription, service and client (a service
takes requests, a client responses, the same way) and one GuardCondition used to
wake the executor (new entities, timer resets, guard triggers, shutdown from another
thread or a signal); the wait timeout is the nearest timer deadline. After a wake-up
all due timers and all samples of all readers are taken at once and queued, so a burst
costs one wait, not one per message. ``spin_once`` still runs one queued callback per
call, as rclpy does; ``spin`` drains the queue.
"""

from __future__ import annotations

import threading
import time
import weakref
from collections import deque
from collections.abc import Callable
from functools import partial
from typing import Any

from cyclonedds.core import DDSException, GuardCondition, WaitSet
from cyclonedds.internal import dds_infinity

from .context import Context, NotInitializedException, delete_entity, get_default_context

__all__ = [
    "Executor",
    "ExternalShutdownException",
    "ShutdownException",
    "SingleThreadedExecutor",
    "MultiThreadedExecutor",
]


class ExternalShutdownException(Exception):
    """The context was shut down (``rclpy.shutdown()``, SIGINT/SIGTERM) while spinning."""


class ShutdownException(Exception):
    """The executor itself was shut down."""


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
        self._subs: list[Any] = []
        self._timers: list[Any] = []
        self._guards: list[Any] = []
        self._session: Any = None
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
    def spin(self) -> None:
        while self._context.ok() and not self._is_shutdown:
            self._spin_once_impl(None, drain=True)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self._spin_once_impl(timeout_sec, drain=False)

    def spin_until_future_complete(self, future: Any, timeout_sec: float | None = None) -> None:
        end = None if timeout_sec is None or timeout_sec < 0 else time.monotonic() + timeout_sec
        while self._context.ok() and not self._is_shutdown and not future.done():
            left = None if end is None else max(0.0, end - time.monotonic())
            self._spin_once_impl(left, drain=False)
            if end is not None and time.monotonic() >= end:
                return

    def _spin_once_impl(self, timeout_sec: float | None, drain: bool) -> None:
        self._spin_thread = threading.get_ident()
        if not self._ready:
            self._wait_for_work(timeout_sec)
        ready = self._ready
        if drain:
            while ready:
                ready.popleft()()
        elif ready:
            ready.popleft()()

    def _ensure_waitset(self) -> None:
        session = self._context.session
        if self._waitset is None or session is not self._session:
            # first spin, or the context was shut down and initialized again
            self._session = session
            self._attached.clear()
            self._waitset = WaitSet(session.participant)
            self._wake_gc = GuardCondition(session.participant)
            self._waitset.attach(self._wake_gc)
            self._dirty = True
            self._context.on_shutdown(self._on_context_shutdown)

    def _sync(self) -> None:
        """Attach/detach ReadConditions to match the nodes' subscriptions."""
        with self._lock:
            self._dirty = False
            subs, timers, guards = [], [], []
            for node in self._nodes:
                subs.extend(node._subscriptions)
                subs.extend(node._services)
                subs.extend(node._clients)
                timers.extend(node._timers)
                guards.extend(node._guards)
            wanted = {id(s.read_condition): s.read_condition for s in subs}
            for key in list(self._attached):
                if key not in wanted:
                    try:
                        self._waitset.detach(self._attached.pop(key))
                    except DDSException:
                        pass
            for key, cond in wanted.items():
                if key not in self._attached:
                    self._waitset.attach(cond)
                    self._attached[key] = cond
            self._subs, self._timers, self._guards = subs, timers, guards

    def _timeout_ns(self, timeout_sec: float | None) -> int:
        if timeout_sec is None or timeout_sec < 0:
            timeout = dds_infinity
        else:
            timeout = int(timeout_sec * 1e9)
        for timer in self._timers:
            due = timer.ns_until_due()
            if due is not None and due < timeout:
                timeout = due
            elif due is None and timer.is_sim and timer.is_ready():
                timeout = 0
        for guard in self._guards:
            if guard._triggered:
                timeout = 0
        return max(timeout, 0)

    def _wait_for_work(self, timeout_sec: float | None) -> None:
        ctx = self._context
        if self._is_shutdown:
            return
        if not ctx.ok():
            raise ExternalShutdownException()
        try:
            self._ensure_waitset()
            if self._dirty:
                self._sync()
            self._waitset.wait(self._timeout_ns(timeout_sec))
            if self._is_shutdown:
                return
            if not ctx.ok():
                raise ExternalShutdownException()
            self._wake_gc.take()
        except (DDSException, NotInitializedException):
            if self._is_shutdown:
                return
            if not ctx.ok():  # shut down (maybe torn down) while we were waiting
                raise ExternalShutdownException() from None
            raise
        self._collect()

    def _collect(self) -> None:
        """Queue every due timer, every available sample and every triggered guard."""
        ready = self._ready
        for timer in self._timers:
            if timer.take_if_due():
                ready.append(timer.execute)
        for sub in self._subs:
            if sub._destroyed:
                continue
            for data, info in sub.take_all():
                ready.append(partial(sub.dispatch, data, info))
        for guard in self._guards:
            if guard.take():
                ready.append(guard.execute)


class SingleThreadedExecutor(Executor):
    """Runs callbacks in the thread that calls spin."""


class MultiThreadedExecutor(SingleThreadedExecutor):
    """Accepted for compatibility; callbacks still run in the spinning thread.

    (rclpy's MultiThreadedExecutor is known to stall at 500 Hz, rclpy issue 1223.)
    """

    def __init__(self, num_threads: int | None = None, *, context: Context | None = None) -> None:
        super().__init__(context=context)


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
