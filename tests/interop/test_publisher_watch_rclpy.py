"""The publisher watch (``nh_node_tools.publisher_watch.PublisherWatch``) on real rclpy.

The plant runs on real rclpy (realtime, alone); two ``ros2 topic pub`` processes publish
valid effort commands: the plant must see two matched publishers on its command topic,
warn, count and list them -- the same code path as on the project's runtime
(``tests/reliability/test_hostile_inputs.py``).
"""

from __future__ import annotations

import json
import signal


def test_plant_on_rclpy_sees_a_second_command_publisher(ros2, tmp_path) -> None:
    summary = tmp_path / "plant.summary.json"
    plant = ros2.popen([ros2.python, "-m", "nh_plant.plant_node", "--ros-args",
                        "-p", "mode:=realtime", "-p", "t_final:=8.0",
                        "-p", "expected_subscribers:=0", "-p", f"summary_file:={summary}"])
    pubs = [ros2.popen(["ros2", "topic", "pub", "-r", "20", "/effort_controller/commands",
                        "std_msgs/msg/Float64MultiArray", "{data: [0.0, 0.0]}"])
            for _ in range(2)]
    try:
        out, _ = plant.communicate(timeout=90)
    finally:
        for p in pubs:
            p.send_signal(signal.SIGINT)
        for p in pubs:
            try:
                p.communicate(timeout=20)
            except Exception:  # noqa: BLE001
                p.kill()
    assert plant.returncode == 0, out
    got = json.loads(summary.read_text())
    cmd = got["publishers"]["/effort_controller/commands"]
    assert got["backend"] == "rclpy"
    assert got["extra_publisher_events"] >= 1 and cmd["max_publishers"] == 2, got
    assert len(cmd["seen"]) == 2, cmd
    assert "2 publishers on /effort_controller/commands, expected 1" in out, out
