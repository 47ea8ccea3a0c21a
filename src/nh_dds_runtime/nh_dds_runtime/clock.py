"""Time points, durations and clocks with rclpy's semantics (integer nanoseconds).

A ``ROSClock`` reads system time until ROS time is activated (``use_sim_time``), then it
returns the last time received on ``/clock``; timers and callers of ``now()`` follow it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from enum import IntEnum
from typing import Any

S_TO_NS = 1_000_000_000

__all__ = ["ClockType", "Duration", "Time", "Clock", "ROSClock", "Infinite", "S_TO_NS"]


class ClockType(IntEnum):
    """Same values as rclpy.clock_type.ClockType."""

    UNINITIALIZED = 0
    ROS_TIME = 1
    SYSTEM_TIME = 2
    STEADY_TIME = 3


_BUILTIN: dict[str, type] = {}


def _builtin(name: str) -> type:
    cls = _BUILTIN.get(name)
    if cls is None:
        from .interfaces import import_message

        cls = _BUILTIN[name] = import_message(f"builtin_interfaces/msg/{name}")
    return cls


class Duration:
    """A signed span of time in nanoseconds."""

    __slots__ = ("_ns",)

    def __init__(self, *, seconds: float = 0, nanoseconds: int = 0) -> None:
        total = int(seconds * S_TO_NS) + int(nanoseconds)
        if total >= 2**63 or total < -(2**63):
            raise OverflowError("Total nanoseconds value is too large to store in C duration.")
        self._ns = total

    @property
    def nanoseconds(self) -> int:
        return self._ns

    def __repr__(self) -> str:
        return f"Duration(nanoseconds={self._ns})"

    def __str__(self) -> str:
        return "Infinite" if self._ns == 2**63 - 1 else f"{self._ns} nanoseconds"

    def __eq__(self, other: object) -> bool:
        return self._ns == other._ns if isinstance(other, Duration) else NotImplemented

    def __lt__(self, other: Duration) -> bool:
        return self._ns < other._ns if isinstance(other, Duration) else NotImplemented

    def __le__(self, other: Duration) -> bool:
        return self._ns <= other._ns if isinstance(other, Duration) else NotImplemented

    def __gt__(self, other: Duration) -> bool:
        return self._ns > other._ns if isinstance(other, Duration) else NotImplemented

    def __ge__(self, other: Duration) -> bool:
        return self._ns >= other._ns if isinstance(other, Duration) else NotImplemented

    def __hash__(self) -> int:
        return hash(self._ns)

    def to_msg(self) -> Any:
        sec, nanosec = divmod(self._ns, S_TO_NS)
        return _builtin("Duration")(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg: Any) -> Duration:
        if type(msg) is not _builtin("Duration"):
            raise TypeError("Must pass a builtin_interfaces.msg.Duration object")
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec)


Infinite = Duration(nanoseconds=2**63 - 1)


class Time:
    """A point in time of a given clock type (non-negative nanoseconds since its epoch)."""

    __slots__ = ("_ns", "_clock_type")

    def __init__(
        self,
        *,
        seconds: float = 0,
        nanoseconds: int = 0,
        clock_type: ClockType = ClockType.SYSTEM_TIME,
    ) -> None:
        if not isinstance(clock_type, ClockType):
            raise TypeError("Clock type must be a ClockType enum")
        if seconds < 0:
            raise ValueError("Seconds value must not be negative")
        if nanoseconds < 0:
            raise ValueError("Nanoseconds value must not be negative")
        total = int(seconds * S_TO_NS) + int(nanoseconds)
        if total >= 2**63:
            raise OverflowError("Total nanoseconds value is too large to store in C time point.")
        self._ns = total
        self._clock_type = clock_type

    @property
    def nanoseconds(self) -> int:
        return self._ns

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    def seconds_nanoseconds(self) -> tuple[int, int]:
        return divmod(self._ns, S_TO_NS)

    def __repr__(self) -> str:
        return f"Time(nanoseconds={self._ns}, clock_type={self._clock_type.name})"

    def _check(self, other: Time) -> None:
        if self._clock_type != other._clock_type:
            raise TypeError("Can't compare times with different clock types")

    def __add__(self, other: Duration) -> Time:
        if not isinstance(other, Duration):
            return NotImplemented
        return Time(nanoseconds=self._ns + other.nanoseconds, clock_type=self._clock_type)

    __radd__ = __add__

    def __sub__(self, other: Time | Duration) -> Time | Duration:
        if isinstance(other, Time):
            self._check(other)
            return Duration(nanoseconds=self._ns - other._ns)
        if isinstance(other, Duration):
            return Time(nanoseconds=self._ns - other.nanoseconds, clock_type=self._clock_type)
        return NotImplemented

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._ns == other._ns

    def __lt__(self, other: Time) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._ns < other._ns

    def __le__(self, other: Time) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._ns <= other._ns

    def __gt__(self, other: Time) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._ns > other._ns

    def __ge__(self, other: Time) -> bool:
        if not isinstance(other, Time):
            return NotImplemented
        self._check(other)
        return self._ns >= other._ns

    def __hash__(self) -> int:
        return hash((self._ns, self._clock_type))

    def to_msg(self) -> Any:
        sec, nanosec = self.seconds_nanoseconds()
        return _builtin("Time")(sec=sec, nanosec=nanosec)

    @classmethod
    def from_msg(cls, msg: Any, clock_type: ClockType = ClockType.ROS_TIME) -> Time:
        if type(msg) is not _builtin("Time"):
            raise TypeError("Must pass a builtin_interfaces.msg.Time object")
        return cls(seconds=msg.sec, nanoseconds=msg.nanosec, clock_type=clock_type)


class Clock:
    """A clock of one type; ``now()`` reads the matching OS clock."""

    def __init__(self, *, clock_type: ClockType = ClockType.SYSTEM_TIME) -> None:
        if not isinstance(clock_type, ClockType) or clock_type == ClockType.UNINITIALIZED:
            raise TypeError("Clock type must be a ClockType enum other than UNINITIALIZED")
        self._clock_type = clock_type

    @property
    def clock_type(self) -> ClockType:
        return self._clock_type

    def now_ns(self) -> int:
        """Current time in integer nanoseconds (no Time object allocation)."""
        if self._clock_type == ClockType.STEADY_TIME:
            return time.monotonic_ns()
        return time.time_ns()

    def now(self) -> Time:
        return Time(nanoseconds=self.now_ns(), clock_type=self._clock_type)

    def __repr__(self) -> str:
        return f"Clock(clock_type={self._clock_type.name})"


class ROSClock(Clock):
    """ROS time: system time unless simulated time is active (then the last /clock value)."""

    def __init__(self) -> None:
        super().__init__(clock_type=ClockType.ROS_TIME)
        self._ros_time_active = False
        self._ros_time_ns = 0
        self._lock = threading.Lock()
        self._listeners: list[Callable[[int, int], None]] = []

    @property
    def ros_time_is_active(self) -> bool:
        return self._ros_time_active

    def now_ns(self) -> int:
        if self._ros_time_active:
            return self._ros_time_ns
        return time.time_ns()

    def _set_ros_time_is_active(self, enabled: bool) -> None:
        with self._lock:
            if self._ros_time_active == enabled:
                return
            before = self.now_ns()
            self._ros_time_active = enabled
            after = self.now_ns()
        self._notify(before, after)

    def set_ros_time_override(self, nanoseconds: int) -> None:
        """Set the simulated time (called by the time source for each /clock message)."""
        with self._lock:
            before = self._ros_time_ns
            self._ros_time_ns = int(nanoseconds)
            active = self._ros_time_active
        if active:
            self._notify(before, self._ros_time_ns)

    def add_jump_listener(self, callback: Callable[[int, int], None]) -> None:
        """``callback(before_ns, after_ns)`` runs whenever the clock is set or switched."""
        self._listeners.append(callback)

    def remove_jump_listener(self, callback: Callable[[int, int], None]) -> None:
        if callback in self._listeners:
            self._listeners.remove(callback)

    def _notify(self, before: int, after: int) -> None:
        for listener in list(self._listeners):
            listener(before, after)
