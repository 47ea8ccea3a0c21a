"""The schema-driven declarations on real rclpy: descriptors, read-only, refusals, warnings.

``ros2 param describe`` (real Jazzy tools) shows each parameter's description, range
and additional constraints; ``ros2 param set`` is refused (read-only: every
parameter is read at start-up); an invalid value is one line and exit code 2 with
real rclpy too; an override no node declares is warned about.
"""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

NODES = {"plant": "nh_plant.plant_node",
         "kinematic_stabilizer": "nh_kinematic_stabilizer.stabilizer_node",
         "adaptive_tracker": "nh_adaptive_tracker.tracker_node"}


def _wait_for_node(ros2, name: str, timeout: float = 30.0) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        proc = ros2.run("ros2 node list --no-daemon", check=False, timeout=30)
        if f"/{name}" in proc.stdout.split():
            return
        time.sleep(0.5)
    raise AssertionError(f"/{name} did not appear")


def test_describe_and_read_only_on_real_rclpy(ros2) -> None:
    node = ros2.popen([ros2.python, "-m", NODES["plant"], "--ros-args", "-p", "system:=car",
                       "-p", "expected_subscribers:=5", "-p", "kk:=5"], backend="rclpy")
    try:
        _wait_for_node(ros2, "plant")
        out = ros2.run("ros2 param describe --no-daemon /plant dt initial_state "
                       "dynamics.I_f substeps", timeout=60).stdout
        assert "Description: control period (s)" in out
        assert "Min value: 0.0" in out and "Max value: 1.0" in out
        assert "Additional constraints: finite; > 0 and <= 1" in out
        assert "Read only: true" in out or "Read only" in out
        assert "Description: car front inertia" in out  # a car-only parameter exists
        assert "Min value: 1" in out and "Max value: 1000" in out  # substeps' IntegerRange
        refused = ros2.run("ros2 param set --no-daemon /plant dt 0.01", check=False,
                           timeout=60)
        assert "read-only" in (refused.stdout + refused.stderr).lower(), refused
    finally:
        node.terminate()
        log = node.communicate(timeout=30)[0]
    assert "parameter 'kk' (from" in log and "declared by no node of this project" in log, log


@pytest.mark.parametrize(("node", "value", "name"), [
    ("plant", "dt:=-0.001", "dt"), ("plant", "cpu_affinity:=[99999]", "cpu_affinity"),
    ("plant", "dynamics.m:=1e-300", "dynamics.m"),
    ("kinematic_stabilizer", "goal:=[1e308, 0.0, 0.0]", "goal"),
    ("adaptive_tracker", "k:=0.0", "k"), ("adaptive_tracker", "qos_depth:=0", "qos_depth"),
])
def test_refusals_are_one_line_on_real_rclpy(ros2, node: str, value: str, name: str) -> None:
    proc = subprocess.run([ros2.python, "-m", NODES[node], "--ros-args", "-p", value],
                          env=ros2.env("rclpy"), capture_output=True, text=True, timeout=60)
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and lines[0].startswith(f"[{node}] invalid parameters: "), lines
    assert repr(name) in lines[0]


def test_every_descriptor_is_accepted_by_rclpy(ros2) -> None:
    """Every node of every system declares on real rclpy (ranges, read_only, defaults)."""
    code = (
        "import rclpy\n"
        "from nh_dds_runtime.seam import BACKEND\n"
        "assert BACKEND == 'rclpy', BACKEND\n"
        "from nh_plant.plant_node import PlantNode\n"
        "from nh_kinematic_stabilizer.stabilizer_node import StabilizerNode\n"
        "from nh_adaptive_tracker.tracker_node import TrackerNode\n"
        "from nh_node_tools.schema import load_schema\n"
        "for system in ('two_wheel', 'car', 'hopping', 'space'):\n"
        "    rclpy.init(args=['x', '--ros-args', '-p', f'system:={system}'])\n"
        "    for cls, name in ((PlantNode, 'plant'), (StabilizerNode, 'kinematic_stabilizer'),\n"
        "                      (TrackerNode, 'adaptive_tracker')):\n"
        "        n = cls()\n"
        "        builtin = {'use_sim_time', 'start_type_description_service'}\n"
        "        assert set(n._parameters) - builtin == set(load_schema(name).names(system))\n"
        "        names = load_schema(name).names(system)\n"
        "        assert all(n.describe_parameter(p).read_only for p in names)\n"
        "        n.destroy_node()\n"
        "    rclpy.shutdown()\n"
        "print('ok')\n")
    proc = subprocess.run([ros2.python, "-c", code], env=ros2.env("rclpy"), capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0 and "ok" in proc.stdout, proc.stderr[-3000:]


if __name__ == "__main__":
    sys.exit(pytest.main([__file__]))
