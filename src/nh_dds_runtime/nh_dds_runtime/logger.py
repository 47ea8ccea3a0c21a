"""rclpy-style loggers writing rcutils' console format.

``[INFO] [1700000000.123456789] [ns.node]: message`` on stderr (``RCUTILS_LOGGING_USE_STDOUT=1``
switches to stdout), ``RCUTILS_CONSOLE_OUTPUT_FORMAT`` and ``RCUTILS_COLORIZED_OUTPUT``
honoured. ``once=``, ``skip_first=`` and ``throttle_duration_sec=`` are tracked per call
site, as in rclpy. Levels come from ``--log-level [name:=]level``; a logger without its
own level inherits the nearest dotted ancestor's, then the default (INFO). Every
emitted line also goes to the registered sinks (``add_sink``): each node's ``/rosout``
publisher (``nh_dds_runtime.rosout``).
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable
from enum import IntEnum
from typing import Any

__all__ = ["LoggingSeverity", "RcutilsLogger", "add_sink", "get_logger", "set_logger_level",
           "get_logger_effective_level", "configure", "remove_sink"]


class LoggingSeverity(IntEnum):
    UNSET = 0
    DEBUG = 10
    INFO = 20
    WARN = 30
    ERROR = 40
    FATAL = 50


_NAMES = {10: "DEBUG", 20: "INFO", 30: "WARN", 40: "ERROR", 50: "FATAL"}
_COLORS = {10: "\033[32m", 20: "", 30: "\033[33m", 40: "\033[31m", 50: "\033[31m"}
_DEFAULT_FORMAT = "[{severity}] [{time}] [{name}]: {message}"

_lock = threading.Lock()
_levels: dict[str, int] = {}
_default_level = int(LoggingSeverity.INFO)
_call_sites: dict[tuple, dict[str, Any]] = {}
#: sink(severity, logger name, message, caller frame, time in ns) for each emitted line
Sink = Callable[[int, str, str, Any, int], None]
_sinks: list[Sink] = []


def add_sink(sink: Sink) -> None:
    """Also hand every emitted line to ``sink`` (after the console)."""
    with _lock:
        if sink not in _sinks:
            _sinks.append(sink)


def remove_sink(sink: Sink) -> None:
    with _lock:
        if sink in _sinks:
            _sinks.remove(sink)


def configure(
    default_level: int | None = None, logger_levels: dict[str, int] | None = None
) -> None:
    """Apply ``--log-level`` settings (called by rclpy.init / Node)."""
    global _default_level
    with _lock:
        if default_level is not None and default_level != 0:
            _default_level = int(default_level)
        for name, level in (logger_levels or {}).items():
            _levels[name] = int(level)


def set_logger_level(name: str, level: int) -> None:
    with _lock:
        if int(level) == LoggingSeverity.UNSET:
            _levels.pop(name, None)
        else:
            _levels[name] = int(level)


def get_logger_effective_level(name: str) -> LoggingSeverity:
    parts = name.split(".") if name else []
    while parts:
        level = _levels.get(".".join(parts))
        if level:
            return LoggingSeverity(level)
        parts.pop()
    return LoggingSeverity(_levels.get("", _default_level) or _default_level)


def _stream() -> Any:
    return sys.stdout if os.environ.get("RCUTILS_LOGGING_USE_STDOUT") == "1" else sys.stderr


def _colorize(stream: Any) -> bool:
    setting = os.environ.get("RCUTILS_COLORIZED_OUTPUT")
    if setting is not None:
        return setting == "1"
    return hasattr(stream, "isatty") and stream.isatty()


def _emit(severity: int, name: str, message: str, frame: Any) -> None:
    now = time.time_ns()
    fmt = os.environ.get("RCUTILS_CONSOLE_OUTPUT_FORMAT") or _DEFAULT_FORMAT
    fields = {
        "severity": _NAMES.get(severity, str(severity)),
        "name": name,
        "message": message,
        "time": f"{now // 1_000_000_000}.{now % 1_000_000_000:09d}",
        "time_as_nanoseconds": str(now),
        "function_name": frame.f_code.co_name if frame else "",
        "file_name": frame.f_code.co_filename if frame else "",
        "line_number": str(frame.f_lineno) if frame else "0",
        "date_time_with_ms": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(now / 1e9))
        + f".{(now // 1_000_000) % 1000:03d}",
    }
    try:
        line = fmt.format(**fields)
    except (KeyError, IndexError, ValueError):
        line = _DEFAULT_FORMAT.format(**fields)
    stream = _stream()
    if _colorize(stream) and _COLORS.get(severity):
        line = f"{_COLORS[severity]}{line}\033[0m"
    try:
        stream.write(line + "\n")
        stream.flush()
    except (OSError, ValueError):
        pass  # closed stream at interpreter shutdown
    for sink in list(_sinks):
        sink(severity, name, message, frame, now)


class RcutilsLogger:
    """Named logger with rclpy's API."""

    def __init__(self, name: str = "") -> None:
        self.name = name

    def get_child(self, name: str) -> RcutilsLogger:
        if not name:
            raise ValueError("Child logger name must not be empty.")
        return RcutilsLogger(f"{self.name}.{name}" if self.name else name)

    def set_level(self, level: int) -> None:
        set_logger_level(self.name, level)

    def get_effective_level(self) -> LoggingSeverity:
        return get_logger_effective_level(self.name)

    def is_enabled_for(self, severity: int) -> bool:
        return int(severity) >= get_logger_effective_level(self.name)

    def log(self, message: Any, severity: int, **kwargs: Any) -> bool:
        """Log ``message``; returns True if it was emitted (rclpy returns the same)."""
        return self._log(message, int(severity), kwargs, sys._getframe(1))

    def _log(self, message: Any, severity: int, kwargs: dict[str, Any], frame: Any) -> bool:
        if not self.is_enabled_for(severity):
            return False
        once = kwargs.pop("once", False)
        skip_first = kwargs.pop("skip_first", False)
        throttle = kwargs.pop("throttle_duration_sec", None)
        clock = kwargs.pop("throttle_time_source_type", None)
        name = kwargs.pop("logger_name", self.name)
        if kwargs:
            raise TypeError(f"unsupported logging keyword(s): {sorted(kwargs)}")
        if once or skip_first or throttle:
            key = (frame.f_code.co_filename, frame.f_lineno, name)
            with _lock:
                state = _call_sites.setdefault(key, {"count": 0, "last": None})
                state["count"] += 1
                if once and state["count"] > 1:
                    return False
                if skip_first and state["count"] == 1:
                    return False
                if throttle:
                    now_ns = clock.now().nanoseconds if clock is not None else time.monotonic_ns()
                    last = state["last"]
                    if last is not None and now_ns - last < float(throttle) * 1e9:
                        return False
                    state["last"] = now_ns
        _emit(severity, name, str(message), frame)
        return True

    def debug(self, message: Any, **kwargs: Any) -> bool:
        return self._log(message, 10, kwargs, sys._getframe(1))

    def info(self, message: Any, **kwargs: Any) -> bool:
        return self._log(message, 20, kwargs, sys._getframe(1))

    def warn(self, message: Any, **kwargs: Any) -> bool:
        return self._log(message, 30, kwargs, sys._getframe(1))

    warning = warn

    def error(self, message: Any, **kwargs: Any) -> bool:
        return self._log(message, 40, kwargs, sys._getframe(1))

    def fatal(self, message: Any, **kwargs: Any) -> bool:
        return self._log(message, 50, kwargs, sys._getframe(1))


def get_logger(name: str) -> RcutilsLogger:
    return RcutilsLogger(name)
