"""``rclpy.timer.Rate``: sleep at a fixed rate, driven by a timer the executor runs.

As in rclpy, ``sleep()`` blocks until the rate's timer fires, so the node must be spun
in another thread (calling it from a callback of a single-threaded executor blocks).
"""

from __future__ import annotations

import threading
from typing import Any

__all__ = ["ROSInterruptException", "Rate"]


class ROSInterruptException(Exception):
    """Raised when an operation is canceled by rclpy shutting down."""

    def __init__(self) -> None:
        super().__init__("rclpy.shutdown() has been called")


class Rate:
    """A utility for sleeping at a fixed rate (``node.create_rate(hz)``)."""

    def __init__(self, timer: Any, *, context: Any) -> None:
        self._timer = timer
        self._is_shutdown = False
        self._is_destroyed = False
        self._event = threading.Event()
        self._lock = threading.Lock()
        self._num_sleepers = 0
        self._timer.callback = self._event.set
        context.on_shutdown(self._on_shutdown)

    def _on_shutdown(self) -> None:
        self._is_shutdown = True
        self.destroy()

    def destroy(self) -> None:
        self._is_destroyed = True
        self._event.set()

    def sleep(self) -> None:
        """Block until the timer fires."""
        if self._is_shutdown:
            raise ROSInterruptException()
        if self._is_destroyed:
            raise RuntimeError("Rate cannot sleep because it has been destroyed")
        with self._lock:
            self._num_sleepers += 1
        try:
            self._event.wait()
        finally:
            with self._lock:
                self._num_sleepers -= 1
                if self._num_sleepers == 0:
                    self._event.clear()
            if self._is_shutdown:
                self.destroy()
                raise ROSInterruptException()
