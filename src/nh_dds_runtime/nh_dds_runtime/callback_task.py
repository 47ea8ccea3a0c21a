"""``rclpy.task.Task``: one callback run by an executor, a plain function or a coroutine.

A coroutine (an ``async def`` callback, or one passed to ``Executor.create_task``) runs
until it awaits a pending ``Future``; the task then registers a done callback on that
future and the executor resumes it when the future completes (a service response, a
future completed by another thread), instead of re-polling every suspended task on
every wake-up as rclpy does. An awaitable this runtime cannot see into is resumed on
every spin.

A task created for an entity whose callback group granted it permission releases the
group (``ending_execution``) when the callback -- the whole coroutine -- is finished.
"""

from __future__ import annotations

import inspect
import threading
import types
from collections.abc import Callable
from typing import Any

from .task import Future

__all__ = ["Task", "awaited_future"]


def awaited_future(coro: Any) -> Future | None:
    """The ``Future`` a suspended coroutine is waiting for, if it awaits one (through
    any chain of coroutines), else None."""
    awaited = getattr(coro, "cr_await", None)
    for _ in range(64):
        if awaited is None:
            return None
        if isinstance(awaited, Future):
            return awaited
        if isinstance(awaited, types.GeneratorType):  # Future.__await__'s generator
            frame = awaited.gi_frame
            owner = frame.f_locals.get("self") if frame is not None else None
            if isinstance(owner, Future):
                return owner
            awaited = awaited.gi_yieldfrom
        elif isinstance(awaited, types.CoroutineType):
            awaited = awaited.cr_await
        else:
            return None
    return None


class Task(Future):
    """Runs ``handler(*args, **kwargs)`` (or steps a coroutine) when called; its result
    or exception completes the task (a ``Future``)."""

    def __init__(self, handler: Callable[..., Any] | Any, args: Any = None, kwargs: Any = None,
                 executor: Any = None, *, entity: Any = None, group: Any = None) -> None:
        super().__init__(executor=executor)
        self._executor_ref = executor
        self._handler = handler
        self._args = tuple(args or ())
        self._kwargs = dict(kwargs or {})
        if inspect.iscoroutinefunction(handler):
            self._handler = handler(*self._args, **self._kwargs)
        self.entity = entity
        self._group = group  # released when the task is finished
        self._executing = False
        self._task_lock = threading.Lock()

    def executing(self) -> bool:
        return self._executing

    def __call__(self) -> None:
        """Run, or resume, the task (a no-op when done or running in another thread)."""
        if self.done() or not self._task_lock.acquire(blocking=False):
            return
        try:
            self._executing = True
            if not inspect.iscoroutine(self._handler):
                try:
                    value = self._handler(*self._args, **self._kwargs)
                except Exception as exc:  # noqa: BLE001 - the task carries it
                    self._finish(None, exc)
                    return
                if not inspect.iscoroutine(value):
                    self._finish(value, None)
                    return
                self._handler = value
            self._step()
        finally:
            self._executing = False
            self._task_lock.release()

    def _step(self) -> None:
        coro = self._handler
        try:
            coro.send(None)
        except StopIteration as stop:
            self._finish(stop.value, None)
            return
        except Exception as exc:  # noqa: BLE001
            self._finish(None, exc)
            return
        executor = self._executor_ref
        if executor is not None:
            executor._task_suspended(self, awaited_future(coro))

    def _finish(self, value: Any, exc: BaseException | None) -> None:
        handler, self._handler, self._args, self._kwargs = self._handler, None, (), {}
        if inspect.iscoroutine(handler):
            handler.close()
        group, self._group = self._group, None
        if group is not None:
            group.ending_execution(self.entity)
        executor = self._executor_ref
        if executor is not None:
            executor._task_finished(self)
        if exc is not None:
            self.set_exception(exc)
        else:
            self.set_result(value)
