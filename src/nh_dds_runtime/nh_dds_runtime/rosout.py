"""``/rosout``: every node's log lines as rcl_interfaces/msg/Log, as rcl_logging_rosout
publishes them (``ros2 topic echo /rosout`` shows them).

Each node has a ``/rosout`` publisher with rcl's QoS (keep-last 1000, reliable,
transient-local, lifespan 10 s: a late subscriber gets the last ten seconds). A line
logged by a node's logger, or by a child of it (``get_logger().get_child('x')``), goes
out on that node's publisher; loggers that belong to no node are console-only, as in
rcl. As rcl does, the first node of a logger name keeps the publisher for that name.
"""

from __future__ import annotations

import threading
from typing import Any

from .clock import S_TO_NS, Duration
from .interfaces import import_message
from .logger import add_sink, remove_sink
from .qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["ROSOUT_QOS", "ROSOUT_TOPIC", "attach", "detach"]

ROSOUT_TOPIC = "/rosout"
ROSOUT_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL,
                        lifespan=Duration(seconds=10))

_lock = threading.Lock()
_publishers: dict[str, Any] = {}  # node logger name -> its /rosout publisher
_inside = threading.local()  # a failing publish that logs must not publish again


def attach(node: Any) -> Any:
    """Create ``node``'s /rosout publisher and route its logger's lines to it."""
    publisher = node.create_publisher(import_message("rcl_interfaces/msg/Log"), ROSOUT_TOPIC,
                                      ROSOUT_QOS)
    with _lock:
        _publishers.setdefault(node.get_logger().name, publisher)
    add_sink(_publish)
    return publisher


def detach(node: Any, publisher: Any) -> None:
    """Stop routing ``node``'s lines (before its publisher is destroyed)."""
    with _lock:
        name = node.get_logger().name
        if _publishers.get(name) is publisher:
            del _publishers[name]
        empty = not _publishers
    if empty:
        remove_sink(_publish)


def _publisher_for(name: str) -> Any:
    with _lock:
        while True:
            publisher = _publishers.get(name)
            if publisher is not None or "." not in name:
                return publisher
            name = name.rpartition(".")[0]


def _publish(severity: int, name: str, message: str, frame: Any, now_ns: int) -> None:
    if getattr(_inside, "active", False):
        return
    publisher = _publisher_for(name)
    if publisher is None:
        return
    log = publisher.msg_type
    code = frame.f_code if frame is not None else None
    sample = log(level=severity, name=name, msg=message,
                 file=code.co_filename if code else "", function=code.co_name if code else "",
                 line=frame.f_lineno if frame is not None else 0)
    sample.stamp.sec, sample.stamp.nanosec = divmod(now_ns, S_TO_NS)
    _inside.active = True
    try:
        publisher.publish(sample)
    except Exception:  # noqa: BLE001 - logging must never fail the caller (e.g. at shutdown)
        pass
    finally:
        _inside.active = False
