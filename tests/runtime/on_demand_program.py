"""An on-demand subscription (nh_node_tools.on_demand) beside an ordinary one; prints
what happened as one JSON line. Runs on either backend, in-process or as a program:

    python on_demand_program.py lean|stock     (real rclpy: tests/interop/test_on_demand_rclpy.py)

``exercise(executor)`` is the whole check (tests/runtime/test_on_demand.py calls it on
the runtime, over DDS and intra-process). Waits for events (counts reached) with
generous wall-clock limits, never for a fixed time.
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any

LIMIT_S = 30.0


def spin_until(executor: Any, done: Any, limit: float = LIMIT_S) -> bool:
    end = time.monotonic() + limit
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
    return bool(done())


def exercise(executor: Any) -> dict[str, Any]:
    """Three samples on the on-demand topic, then one on an ordinary topic: the executor
    runs the ordinary one only; ``take_waiting`` then runs the three, in order."""
    from nh_dds_runtime.seam import Node, QoSProfile, import_message
    from nh_node_tools.on_demand import read_on_demand, take_waiting

    Int32 = import_message("std_msgs/msg/Int32")
    qos = QoSProfile(depth=10)
    talker, listener = Node("on_demand_talker"), Node("on_demand_listener")
    got: dict[str, list[int]] = {"on_demand": [], "ordinary": [], "witness": []}
    on_demand = listener.create_subscription(
        Int32, "on_demand_numbers", lambda m: got["on_demand"].append(m.data), qos)
    read_on_demand(on_demand)
    listener.create_subscription(Int32, "ordinary_numbers",
                                 lambda m: got["ordinary"].append(m.data), qos)
    # an ordinary subscription to the same topic: when it has the samples, the
    # on-demand reader beside it has them too (one process, one participant)
    talker.create_subscription(Int32, "on_demand_numbers",
                               lambda m: got["witness"].append(m.data), qos)
    pub = talker.create_publisher(Int32, "on_demand_numbers", qos)
    trigger = talker.create_publisher(Int32, "ordinary_numbers", qos)
    executor.add_node(talker)
    executor.add_node(listener)
    out: dict[str, Any] = {"executor": type(executor).__name__}
    out["matched"] = spin_until(executor, lambda: pub.get_subscription_count() >= 2
                                and trigger.get_subscription_count() >= 1)
    for i in (1, 2, 3):
        pub.publish(Int32(data=i))
    out["witnessed"] = spin_until(executor, lambda: len(got["witness"]) >= 3)
    trigger.publish(Int32(data=7))
    out["triggered"] = spin_until(executor, lambda: got["ordinary"] == [7])
    if hasattr(executor, "_events_due"):  # LeanExecutor: the next turn is rclpy's own
        executor._events_due = 0.0  # (its delegated turn, once a second otherwise)
    for _ in range(5):  # what is ready now would run in these
        executor.spin_once(timeout_sec=0.0)
    out["before_take"] = list(got["on_demand"])
    out["taken"] = take_waiting(on_demand)
    out["after_take"] = list(got["on_demand"])
    out["taken_again"] = take_waiting(on_demand)
    pub.publish(Int32(data=4))
    out["witnessed_4"] = spin_until(executor, lambda: len(got["witness"]) >= 4)
    out["taken_4"] = take_waiting(on_demand)
    out["last"] = got["on_demand"][-1:]
    for node in (talker, listener):
        executor.remove_node(node)
        node.destroy_node()
    return out


def main() -> None:
    import rclpy
    from nh_node_tools.rclpy_executor import LeanExecutor
    from rclpy.executors import SingleThreadedExecutor

    rclpy.init()
    executor = LeanExecutor() if sys.argv[1] == "lean" else SingleThreadedExecutor()
    out = exercise(executor)
    executor.shutdown()
    rclpy.shutdown()
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
