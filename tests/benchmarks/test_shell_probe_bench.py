"""The rclcpp shell probe stays the graph's twin, and its bench reports what it measured.

Building and running the probe takes a ROS 2 Jazzy with rclcpp and ~3 minutes
(``benchmarks/shell_probe_bench.py``); these checks are the cheap part that keeps it
from measuring a graph it is no longer part of (a renamed topic or node would leave
the plant waiting for subscribers, or the tracker pairing nothing).
"""

from __future__ import annotations

import re

import shell_probe_bench as bench
from nh_bringup.graph_config import NODES
from nh_kinematics.graph_topics import GRAPH_TOPICS

SOURCE = (bench.PROBE / "src" / "shell_probe.cpp").read_text()


def _cpp_type(ros_type: str) -> str:
    pkg, _, name = ros_type.split("/")
    return f"{pkg}::msg::{name}"


def test_the_probe_uses_the_graphs_topics_types_and_node_names() -> None:
    aliases = dict(re.findall(r"using (\w+) = ([\w:]+);", SOURCE))
    endpoints = re.findall(r"create_(?:subscription|publisher)<(\w+)>\(\s*\"([^\"]+)\"", SOURCE)
    # the shared state input (2), v_d out and in, the command out
    assert len(endpoints) == 5, endpoints
    for alias, topic in endpoints:
        assert topic in GRAPH_TOPICS, f"{topic} is not a graph topic"
        assert aliases[alias] == _cpp_type(GRAPH_TOPICS[topic]), (alias, topic)
    names = set(re.findall(r": ControllerShell\(\"(\w+)\"\)", SOURCE))
    assert names == {name for name, _ in NODES} - {"plant"}
    for node, *_ in bench.CONTROLLERS:
        assert node in names


def _run(steps_per_s: float, cpu: dict[str, float] | None = None) -> dict:
    run = {"steps_per_s": steps_per_s, "steps": 8000, "missed_fraction": 0.001,
           "latency_p99_ms": 0.8}
    if cpu:
        run["cpu"], run["cpu_total"] = cpu, sum(cpu.values())
    return run


def test_report_takes_each_ratio_against_the_relay_of_its_own_repeat() -> None:
    cpu = {"kinematic_stabilizer": 0.05, "adaptive_tracker": 0.07, "plant": 0.2}
    names = [v.label for v in bench.VARIANTS]
    result = {
        "repeats": 2, "seconds": 1.0,
        "relays": {"ring": [4000.0, 2000.0], "graph": [2000.0, 1000.0]},
        "runs": {"lockstep": {n: [_run(3000.0), _run(1600.0)] for n in names},
                 "realtime": {n: [_run(500.0, cpu), _run(500.0, cpu)] for n in names}},
    }
    text = bench.report(result)
    row = next(line for line in text.splitlines()
               if line.startswith(f"| lockstep, {names[0]}"))
    # 3000/4000 and 1600/2000 (not 3000/2000 or 4600/6000): median 77.5 of 75 and 80
    assert "75 / 78 / 80 % of the ring relay" in row, row
    assert "150 / 155 / 160 % of the graph relay" in row, row
    rt = next(line for line in text.splitlines() if line.startswith(f"| realtime 500 Hz, "
                                                                   f"{names[2]}"))
    assert "0.32 / 0.32 / 0.32 (target < 0.5" in rt and "missed 0.10 / 0.10 / 0.10 %" in rt, rt
    composed = next(v.label for v in bench.VARIANTS if v.composed)  # not a 3-process target
    row = next(line for line in text.splitlines() if line.startswith(f"| lockstep, {composed}"))
    assert "target" not in row, row

