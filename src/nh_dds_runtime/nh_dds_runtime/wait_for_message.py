"""``rclpy.wait_for_message.wait_for_message``: block until one message arrives.

As rclpy does, a temporary subscription is created on the node (so it is announced on
the graph while waiting) and destroyed afterwards; the wait is on its own DDS wait set,
so it works whether or not the node is being spun elsewhere, and returns early, with
``(False, None)``, when the context is shut down.
"""

from __future__ import annotations

import threading
import time
from typing import Any

from cyclonedds.core import DDSException, GuardCondition, WaitSet

from .context import delete_entity
from .qos import QoSProfile

__all__ = ["wait_for_message"]


def wait_for_message(
    msg_type: Any,
    node: Any,
    topic: str,
    *,
    qos_profile: QoSProfile | int = 1,
    time_to_wait: float = -1,
) -> tuple[bool, Any]:
    """``(True, msg)`` for the next message on ``topic``, or ``(False, None)`` after
    ``time_to_wait`` seconds (negative: forever) or on shutdown."""
    got: list[Any] = []
    arrived = threading.Event()

    def keep(msg: Any) -> None:
        if not got:
            got.append(msg)
        arrived.set()

    context = node.context
    sub = node.create_subscription(msg_type, topic, keep, qos_profile)
    participant = context.session.participant
    waitset = WaitSet(participant)
    stop = GuardCondition(participant)

    def on_shutdown() -> None:
        try:
            stop.set(True)
        except DDSException:
            pass

    context.on_shutdown(on_shutdown)
    try:
        waitset.attach(sub.read_condition)
        waitset.attach(stop)
        end = None if time_to_wait is None or time_to_wait < 0 else (
            time.monotonic() + time_to_wait)
        while not arrived.is_set() and context.ok():
            left = None if end is None else end - time.monotonic()
            if left is not None and left <= 0:
                break
            # bounded slices: a spinning executor may take the sample first (then its
            # dispatch sets ``arrived``)
            slice_ns = int(min(0.05 if left is None else left, 0.05) * 1e9)
            waitset.wait(max(slice_ns, 0))
            # (a publisher of this process may have handed it over without DDS)
            for data, info in (*sub.take_all(), *sub.take_intra()):
                sub.dispatch(data, info)
                if got:
                    break
    finally:
        context.remove_on_shutdown(on_shutdown)
        if context.ok():
            for cond in (sub.read_condition, stop):
                try:
                    waitset.detach(cond)
                except DDSException:
                    pass
            delete_entity(waitset)
            delete_entity(stop)
            node.destroy_subscription(sub)
    return (True, got[0]) if got else (False, None)
