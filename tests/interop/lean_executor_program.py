"""Every kind of rclpy entity on one executor; prints what each did as one JSON line
(tests/interop/test_lean_executor.py).

    python lean_executor_program.py lean|stock

Waits for events (counts reached), each with a generous wall-clock limit, never for a
fixed time. ``stock`` runs the same program on rclpy's own SingleThreadedExecutor: the
expectations are rclpy's, the lean executor must meet them too.
"""

from __future__ import annotations

import json
import sys
import time

import rclpy
from nh_node_tools.rclpy_executor import LeanExecutor
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Int32
from std_srvs.srv import SetBool

LIMIT_S = 30.0


def spin_until(executor, done, limit: float = LIMIT_S) -> bool:  # noqa: ANN001
    end = time.monotonic() + limit
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.1)
    return bool(done())


def main() -> None:
    kind = sys.argv[1]
    rclpy.init()
    executor = LeanExecutor() if kind == "lean" else SingleThreadedExecutor()
    node = rclpy.create_node("lean_executor_program")
    executor.add_node(node)
    out: dict[str, object] = {"executor": type(executor).__name__}
    got: dict[str, list] = {"timer": [], "sub": [], "info": [], "async": [], "guard": [],
                            "incompatible": [], "second": []}

    node.create_timer(0.01, lambda: got["timer"].append(1))
    qos = QoSProfile(depth=100)
    pub = node.create_publisher(Int32, "lean_numbers", qos)
    node.create_subscription(Int32, "lean_numbers", lambda m: got["sub"].append(m.data), qos)
    node.create_subscription(Int32, "lean_numbers",
                             lambda m, info: got["info"].append(info["source_timestamp"] > 0),
                             qos)

    async def async_callback(msg: Int32) -> None:
        got["async"].append(msg.data)

    node.create_subscription(Int32, "lean_numbers", async_callback, qos)
    # matched discovery takes a moment: publish once every subscription sees the publisher
    spin_until(executor, lambda: pub.get_subscription_count() >= 3)
    for i in range(50):
        pub.publish(Int32(data=i))
    spin_until(executor, lambda: len(got["sub"]) >= 50 and len(got["async"]) >= 50
               and len(got["info"]) >= 50)
    out["sub"] = got["sub"][:50] == list(range(50))
    out["async"] = sorted(got["async"][:50]) == list(range(50))
    out["info"] = len(got["info"]) >= 50 and all(got["info"])
    out["timer"] = spin_until(executor, lambda: len(got["timer"]) >= 5)

    def answer(req: SetBool.Request, res: SetBool.Response) -> SetBool.Response:
        res.success, res.message = req.data, "answered"
        return res

    srv = node.create_service(SetBool, "lean_service", answer)
    client = node.create_client(SetBool, "lean_service")
    spin_until(executor, client.service_is_ready)
    future = client.call_async(SetBool.Request(data=True))
    executor.spin_until_future_complete(future, timeout_sec=LIMIT_S)
    out["service"] = future.done() and future.result().message == "answered"

    # a subscription ready at every wait (its callback republishes) must not starve a
    # service request or its response
    busy_pub = node.create_publisher(Int32, "lean_busy", qos)
    busy = node.create_subscription(Int32, "lean_busy", busy_pub.publish, qos)
    spin_until(executor, lambda: busy_pub.get_subscription_count() >= 1)
    busy_pub.publish(Int32(data=7))
    future = client.call_async(SetBool.Request(data=False))
    executor.spin_until_future_complete(future, timeout_sec=LIMIT_S)
    out["busy_service"] = future.done() and future.result().message == "answered"
    node.destroy_subscription(busy)

    gc = node.create_guard_condition(lambda: got["guard"].append(1))
    gc.trigger()
    out["guard"] = spin_until(executor, lambda: len(got["guard"]) >= 1)

    # a best-effort publisher cannot serve a reliable subscription: rclpy reports it
    events = SubscriptionEventCallbacks(incompatible_qos=lambda e: got["incompatible"].append(1))
    node.create_subscription(Int32, "lean_qos", lambda m: None,
                             QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE),
                             event_callbacks=events)
    node.create_publisher(Int32, "lean_qos",
                          QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    out["incompatible_qos"] = spin_until(executor, lambda: len(got["incompatible"]) >= 1)

    second = rclpy.create_node("lean_executor_second")
    second.create_timer(0.01, lambda: got["second"].append(1))
    executor.add_node(second)
    out["added_node"] = spin_until(executor, lambda: len(got["second"]) >= 3)

    # an entity destroyed between spins is no longer served, and nothing breaks
    doomed_count = []
    doomed = node.create_subscription(Int32, "lean_numbers",
                                      lambda m: doomed_count.append(m.data), qos)
    spin_until(executor, lambda: pub.get_subscription_count() >= 4)
    node.destroy_subscription(doomed)
    before = len(got["sub"])
    pub.publish(Int32(data=99))
    spin_until(executor, lambda: len(got["sub"]) > before)
    out["destroyed"] = doomed_count == [] and got["sub"][-1] == 99

    def failing(msg: Int32) -> None:
        raise RuntimeError("callback failed")

    node.create_subscription(Int32, "lean_fail", failing, qos)
    fail_pub = node.create_publisher(Int32, "lean_fail", qos)
    spin_until(executor, lambda: fail_pub.get_subscription_count() >= 1)
    fail_pub.publish(Int32(data=1))
    raised = ""
    end = time.monotonic() + LIMIT_S
    while not raised and time.monotonic() < end:
        try:
            executor.spin_once(timeout_sec=0.1)
        except RuntimeError as exc:
            raised = str(exc)
    out["exception"] = raised == "callback failed"
    out["callbacks"] = sum(map(len, got.values()))
    out["delegated_turns"] = getattr(executor, "delegated_turns", None)
    del srv
    executor.shutdown()
    second.destroy_node()
    node.destroy_node()
    rclpy.try_shutdown()
    print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
