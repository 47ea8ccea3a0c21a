"""``rclpy.task.Future``: the result of a service call, completed by the executor.

Done callbacks run in the thread that completes the future (the executor's, for a
service response) or at once when added to a future that is already done.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Generator
from typing import Any

__all__ = ["Future"]


class Future:
    """A value that is set once, later: ``done()``, ``result()``, done callbacks."""

    def __init__(self, *, executor: Any = None) -> None:
        self._lock = threading.Lock()
        self._state = "pending"  # pending, done, cancelled
        self._result: Any = None
        self._exception: BaseException | None = None
        self._callbacks: list[Callable[[Future], None]] = []

    def __await__(self) -> Generator[None, None, Any]:
        while not self.done():
            yield
        return self.result()

    def done(self) -> bool:
        return self._state != "pending"

    def cancelled(self) -> bool:
        return self._state == "cancelled"

    def cancel(self) -> None:
        self._complete("cancelled", None, None)

    def result(self) -> Any:
        """The result (None while pending or after cancel); raises a set exception."""
        if self._exception is not None:
            raise self._exception
        return self._result

    def exception(self) -> BaseException | None:
        return self._exception

    def set_result(self, result: Any) -> None:
        self._complete("done", result, None)

    def set_exception(self, exception: BaseException) -> None:
        self._complete("done", None, exception)

    def add_done_callback(self, callback: Callable[[Future], None]) -> None:
        with self._lock:
            if self._state == "pending":
                self._callbacks.append(callback)
                return
        callback(self)

    def _complete(self, state: str, result: Any, exception: BaseException | None) -> None:
        with self._lock:
            if self._state != "pending":
                return
            self._state, self._result, self._exception = state, result, exception
            callbacks, self._callbacks = self._callbacks, []
        for callback in callbacks:
            callback(self)
