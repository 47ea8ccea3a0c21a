"""Subscriptions a node reads when it needs them, not when a sample arrives.

A subscription costs its node a wake-up per sample: the executor's wait returns, takes
the sample and runs the callback. An input that is only used together with another,
later one (the tracker's state, needed when the desired velocity computed from that
state arrives) can instead wait in its reader and be taken then: one wake-up a period
instead of two. This is rclcpp's idiom (a subscription in a callback group no executor
spins, read with ``Subscription::take``), written for both backends:

* ``read_on_demand(sub)``: the executors leave ``sub`` out of their wait set. On this
  project's runtime and on real rclpy with the lean executor (``rclpy_executor``) it
  then wakes nothing; on rclpy's own executor it still runs on arrival as before
  (correct, without the saving).
* ``take_waiting(sub)``: runs ``sub``'s callback, in the calling thread, for every
  sample waiting, oldest first; returns how many.

Samples wait up to the subscription's history depth (older ones fall out, as in any
reader), so the node must take them at least that often.
"""

from __future__ import annotations

from typing import Any

__all__ = ["read_on_demand", "take_waiting"]


def read_on_demand(subscription: Any) -> None:
    """Make ``subscription`` wake no executor (module docstring)."""
    native = getattr(subscription, "read_on_demand", None)
    if native is not None:  # the runtime's own
        native()
        return
    subscription.on_demand = True  # read by rclpy_executor.LeanExecutor


def take_waiting(subscription: Any) -> int:
    """Run ``subscription``'s callback for each waiting sample; how many there were."""
    native = getattr(subscription, "take_waiting", None)
    if native is not None:  # the runtime's own
        return native()
    from rclpy.subscription import Subscription  # only on the rclpy backend

    handle = subscription.handle
    only_message = subscription._callback_type is Subscription.CallbackType.MessageOnly
    count = 0
    while True:
        with handle:
            taken = handle.take_message(subscription.msg_type, subscription.raw)
        if taken is None:
            return count
        count += 1
        if only_message:
            subscription.callback(taken[0])
        else:
            subscription.callback(*taken)
