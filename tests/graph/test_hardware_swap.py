"""The controllers need nothing from the simulator beyond its three topics.

A separate process that is not nh_plant (tests/graph/hardware_standin.py:
its own physics with different mass and inertia, its own joint order, a
caster joint the controllers do not use, wall-clock stamps, no /clock)
replaces the plant, as a ros2_control robot would. The stabilizer and
tracker, started exactly as in a graph run with realtime semantics (composed
in one container, as the README recommends for hardware), drive it towards the goal.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

from dds_domains import node_env
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_processes import start_child, stop_children

HERE = Path(__file__).resolve().parent


def test_controllers_drive_a_plant_like_process(tmp_path, domain_id: int) -> None:
    env = node_env(domain_id)
    run = GraphRun(system="two_wheel", run_dir=tmp_path, params_file=CONFIG_DIR /
                   "two_wheel.yaml", overrides=["system:=two_wheel", "mode:=realtime"],
                   record=False, quiet=True)
    # The controllers composed in one process beside a separate driver: the layout the
    # README recommends for hardware.
    controllers = [start_child(run, ["kinematic_stabilizer", "adaptive_tracker"], env)]
    x0 = (0.6, 0.5, 0.3)
    try:
        robot = subprocess.run(
            [sys.executable, str(HERE / "hardware_standin.py"), "20", *map(str, x0)],
            env=env, capture_output=True, text=True, timeout=120)
    finally:
        stop_children(controllers)
    assert robot.returncode == 0, robot.stderr[-2000:]
    line = next(ln for ln in robot.stdout.splitlines() if ln.startswith("RESULT"))
    x, y, th, commands, states = (float(a) for a in line.split()[1:])
    # The controllers answer the driver's states, not a trickle: more commands than the
    # tracker's 100 Hz stale check alone would send (0.2 a state). Counted against the
    # states the driver published, not the 10,000 of 20 s at 500 Hz: 5325 commands
    # arrived beside a second test worker (a loaded machine coalesces states).
    assert commands > 0.3 * states > 0, f"{commands} effort commands for {states} states"
    start = max(abs(a) for a in x0)
    final = max(abs(x), abs(y), abs(math.remainder(th, 2 * math.pi)))
    # 20 s of the law from this start: the error falls several-fold (in-process
    # runs of the same law reach rho ~ 0.1 at 20 s).
    assert final < 0.35 * start, (x, y, th)
    for name in ("kinematic_stabilizer", "adaptive_tracker"):
        summary = json.loads((tmp_path / f"{name}.summary.json").read_text())
        assert summary["ignored_joints"] == ["caster_wheel_joint"], name
