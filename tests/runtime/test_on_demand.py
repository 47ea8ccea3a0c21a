"""On-demand subscriptions (nh_node_tools.on_demand) on this runtime: the executor never
runs them (over DDS or intra-process), ``take_waiting`` runs each waiting sample once,
in order, in the caller's thread. The same program on real rclpy:
tests/interop/test_on_demand_rclpy.py."""

from __future__ import annotations

import pytest
from nh_dds_runtime.seam import SingleThreadedExecutor
from on_demand_program import exercise

EXPECTED = {"matched": True, "witnessed": True, "triggered": True, "before_take": [],
            "taken": 3, "after_take": [1, 2, 3], "taken_again": 0, "witnessed_4": True,
            "taken_4": 1, "last": [4]}


@pytest.mark.parametrize("intra_process", [False, True], ids=["dds", "intra_process"])
def test_only_take_waiting_runs_an_on_demand_subscription(ros, intra_process: bool) -> None:
    from nh_dds_runtime.context import get_default_context

    context = get_default_context()
    context.use_intra_process_comms = intra_process  # as the container sets it
    executor = SingleThreadedExecutor()
    try:
        out = exercise(executor)
    finally:
        context.use_intra_process_comms = False
        executor.shutdown()
    assert {k: out[k] for k in EXPECTED} == EXPECTED, out


def test_the_executor_leaves_it_out_of_its_wait_set(ros) -> None:
    """Structural: its read condition is not attached, an ordinary one is."""
    from nh_dds_runtime.seam import Node, import_message
    from nh_node_tools.on_demand import read_on_demand

    Int32 = import_message("std_msgs/msg/Int32")
    node = Node("on_demand_wait_set")
    polled = node.create_subscription(Int32, "a", lambda m: None, 10)
    ordinary = node.create_subscription(Int32, "b", lambda m: None, 10)
    read_on_demand(polled)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.spin_once(timeout_sec=0.0)
    assert id(ordinary.read_condition) in executor._attached
    assert id(polled.read_condition) not in executor._attached
    executor.shutdown()
    node.destroy_node()
