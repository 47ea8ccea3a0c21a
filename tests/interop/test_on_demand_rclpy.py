"""On-demand subscriptions (nh_node_tools.on_demand) on real rclpy: with the lean
executor only ``take_waiting`` runs them; rclpy's own executor still runs them on
arrival (no saving, nothing lost) and ``take_waiting`` then finds nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

PROGRAM = Path(__file__).resolve().parents[1] / "runtime" / "on_demand_program.py"
SHARED = {"matched": True, "witnessed": True, "triggered": True, "witnessed_4": True}


@pytest.mark.parametrize("kind", ["lean", "stock"])
def test_on_demand_subscription_on_rclpy(ros2, kind: str) -> None:  # noqa: ANN001
    proc = ros2.run([ros2.python, str(PROGRAM), kind], timeout=300)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    assert lines, proc.stdout[-3000:] + proc.stderr[-3000:]
    out = json.loads(lines[-1])
    assert {k: out[k] for k in SHARED} == SHARED, out
    if kind == "lean":
        assert out["executor"] == "LeanExecutor"
        assert (out["before_take"], out["taken"], out["after_take"], out["taken_again"],
                out["taken_4"], out["last"]) == ([], 3, [1, 2, 3], 0, 1, [4]), out
    else:  # rclpy's own executor ran them as they came
        assert out["before_take"] == [1, 2, 3] and out["taken"] == 0, out
