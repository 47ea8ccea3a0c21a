"""``rclpy.callback_groups``: which callbacks an executor may run at the same time.

The same classes and protocol as rclpy (``can_execute``, ``beginning_execution``,
``ending_execution``), so a custom group written for rclpy (the token bucket of
ros2/examples' ``custom_callback_group.py``) works unchanged. Every node has a
``MutuallyExclusiveCallbackGroup`` as its default group; an entity created with
``callback_group=`` joins that group instead.

A coroutine callback (``async def``) holds its group from its start until it returns,
as in rclpy: a mutually exclusive group then runs nothing else meanwhile.
"""

from __future__ import annotations

import weakref
from threading import Lock
from typing import Any

__all__ = ["CallbackGroup", "MutuallyExclusiveCallbackGroup", "ReentrantCallbackGroup"]


class CallbackGroup:
    """Base class: subclasses implement the three execution methods."""

    def __init__(self) -> None:
        super().__init__()
        self.entities: set = set()

    def add_entity(self, entity: Any) -> None:
        """Add a subscription, timer, client, service or guard condition to the group."""
        self.entities.add(weakref.ref(entity))

    def has_entity(self, entity: Any) -> bool:
        return weakref.ref(entity) in self.entities

    def can_execute(self, entity: Any) -> bool:
        raise NotImplementedError()

    def beginning_execution(self, entity: Any) -> bool:
        """Permission to run ``entity``'s callback; if True, ``ending_execution`` follows."""
        raise NotImplementedError()

    def ending_execution(self, entity: Any) -> None:
        raise NotImplementedError()


class ReentrantCallbackGroup(CallbackGroup):
    """Callbacks run in parallel without restriction."""

    def can_execute(self, entity: Any) -> bool:
        return True

    def beginning_execution(self, entity: Any) -> bool:
        return True

    def ending_execution(self, entity: Any) -> None:
        pass


class MutuallyExclusiveCallbackGroup(CallbackGroup):
    """At most one callback of the group runs at a time."""

    def __init__(self) -> None:
        super().__init__()
        self._active_entity: Any = None
        self._lock = Lock()

    def can_execute(self, entity: Any) -> bool:
        with self._lock:
            return self._active_entity is None

    def beginning_execution(self, entity: Any) -> bool:
        with self._lock:
            if self._active_entity is None:
                self._active_entity = entity
                return True
        return False

    def ending_execution(self, entity: Any) -> None:
        with self._lock:
            self._active_entity = None


BUILTIN_GROUPS = (MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup)
