"""The graph runner stopped by a signal: Ctrl-C (SIGINT) and SIGTERM (``kill``, a CI
job's or a service manager's stop) both stop the graph cleanly -- producers first, the
recorder once it has written its backlog -- print and write the summary naming the
signal, and exit with 128 + the signal number; no traceback, a readable bag."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from nh_bag.check import check_structure
from nh_dds_runtime.seam import Node, import_message, rclpy

JointState = import_message("sensor_msgs/msg/JointState")


def _wait_for(predicate, proc: subprocess.Popen, what: str, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not predicate():
        assert proc.poll() is None, f"the runner exited ({proc.returncode}) before {what}"
        assert time.monotonic() < end, f"no {what} within {timeout} s"
        time.sleep(0.01)


@pytest.mark.parametrize(("sig", "code", "failure"), [
    (signal.SIGTERM, 143, "terminated (SIGTERM)"),
    (signal.SIGINT, 130, "interrupted (Ctrl-C)"),
])
@pytest.mark.parametrize("quiet", [True, False], ids=["quiet", "progress"])
def test_a_signal_stops_the_graph_cleanly(sig, code, failure, quiet, tmp_path: Path,
                                          domain_id: int) -> None:
    cmd = [sys.executable, "-m", "nh_bringup.graph", "--mode", "realtime", "--t-final",
           "300", "--backend", "dds", "--domain-id", str(domain_id), "--run-dir",
           str(tmp_path)] + (["--quiet"] if quiet else [])
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=env)
    rclpy.init(args=[], domain_id=domain_id)
    try:
        node = Node("signal_test_listener")
        states: list[object] = []
        node.create_subscription(JointState, "/joint_states", states.append, 10)
        _wait_for(lambda: rclpy.spin_once(node, timeout_sec=0.05) or len(states) >= 50, proc,
                  "50 joint states from the plant")
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=120)
    finally:
        rclpy.try_shutdown()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, out
    assert "Traceback" not in out, out
    assert f"[graph] FAILED: {failure}" in out, out
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failure"] == failure
    # every node stopped on the runner's SIGINT and wrote its summary
    assert set(summary["nodes"]) >= {"plant", "kinematic_stabilizer", "adaptive_tracker",
                                     "recorder"}, summary["nodes"].keys()
    assert summary["nodes"]["plant"]["steps"] > 0
    assert summary["nodes"]["recorder"]["recorded"] > 0
    assert check_structure(tmp_path / "bag").ok
