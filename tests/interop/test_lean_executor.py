"""The lean rclpy executor (nh_node_tools.rclpy_executor) on real rclpy.

``lean_executor_program.py`` puts every kind of entity on one executor -- sync and
coroutine subscription callbacks, a MessageInfo callback, a timer, a service and its
client (also beside a subscription that is ready at every wait), a guard
condition, an incompatible-QoS event, a node added while spinning, a
subscription destroyed, a callback that raises -- and says what each did. rclpy's own
SingleThreadedExecutor sets the expectations; the lean one must meet every one, with
most callbacks on its own path (not handed to rclpy's spin).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
EXPECTED = ("sub", "async", "info", "timer", "service", "busy_service", "guard",
            "incompatible_qos",
            "added_node", "destroyed", "exception")


def _program(ros2, kind: str) -> dict:  # noqa: ANN001
    proc = ros2.run([ros2.python, str(HERE / "lean_executor_program.py"), kind], timeout=300)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(lines[-1])


@pytest.mark.parametrize("kind", ["stock", "lean"])
def test_every_entity_kind_is_served(ros2, kind: str) -> None:
    out = _program(ros2, kind)
    assert out["executor"] == ("LeanExecutor" if kind == "lean" else "SingleThreadedExecutor")
    failed = [name for name in EXPECTED if out.get(name) is not True]
    assert not failed, out
    if kind == "lean":
        # ~160 callbacks: the coroutine subscription (50), the service, its client, the
        # guard, the QoS event and the periodic event turns go through rclpy's spin
        assert out["delegated_turns"] < out["callbacks"] * 0.8, out


def test_nodes_use_the_lean_executor_on_rclpy(ros2) -> None:
    """run_nodes picks it on real rclpy; NH_RCLPY_EXECUTOR=stock picks rclpy's own."""
    code = ("from nh_node_tools.node_tools import single_threaded_executor as f; "
            "import rclpy; rclpy.init(); print(type(f(None)).__name__)")
    lean = ros2.run([ros2.python, "-c", code]).stdout.split()[-1]
    stock = ros2.run([ros2.python, "-c", code], NH_RCLPY_EXECUTOR="stock").stdout.split()[-1]
    assert (lean, stock) == ("LeanExecutor", "SingleThreadedExecutor")
