"""Two robots in one DDS domain, namespaced, as ros2_control setups share a network.

Two lockstep graphs (``./nh graph --namespace /robot1`` and ``/robot2``, different
starts) run at the same time on the same ``ROS_DOMAIN_ID``. Lockstep is deterministic,
so each must end exactly where the in-process simulator of its own parameters ends: a
single message of the other robot (state, command, v_d) would change that. Each robot's
bag holds its own namespace's topics only, every message once.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
from dds_domains import claim_domain
from nh_bag.check import check_structure
from nh_bag.reader import open_bag
from nh_bringup.graph_config import CONFIG_DIR
from nh_bringup.params import closed_loop_config
from nh_experiments.closed_loop import simulate
from nh_kinematics.graph_topics import GRAPH_TOPICS

T_FINAL = 3.0
ROBOTS = {"/robot1": [], "/robot2": ["plant:initial_state:=[-1.0, 0.5, -0.3]"]}


def test_two_namespaced_robots_share_a_domain(tmp_path) -> None:
    did, fd = claim_domain(os.getpid() * 3 + 17)
    procs = {}
    try:
        for ns, extra in ROBOTS.items():
            cmd = [sys.executable, "-m", "nh_bringup.graph", "--system", "two_wheel",
                   "--t-final", str(T_FINAL), "--namespace", ns, "--domain-id", str(did),
                   "--run-dir", str(tmp_path / ns.strip("/")), "--quiet", "--timeout", "300"]
            for ov in extra:
                cmd += ["-p", ov]
            procs[ns] = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                         text=True)
        outputs = {ns: p.communicate(timeout=400)[0] for ns, p in procs.items()}
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
        os.close(fd)
    steps = round(T_FINAL / 0.002)
    for ns, extra in ROBOTS.items():
        assert procs[ns].returncode == 0, outputs[ns]
        run_dir = tmp_path / ns.strip("/")
        summary = json.loads((run_dir / "summary.json").read_text())
        plant = summary["nodes"]["plant"]
        assert plant["steps"] == steps and plant["rejected_commands"] == 0, plant
        reference = simulate(closed_loop_config(CONFIG_DIR / "two_wheel.yaml",
                                                ["system:=two_wheel", f"t_final:={T_FINAL}",
                                                 *extra]))
        np.testing.assert_allclose(plant["x_final"], reference.x_final, rtol=0, atol=1e-9)
        # converging: the distance to the goal shrinks over the run
        start = np.abs(np.array(plant["x0"]) - plant["goal"]).max()
        assert np.abs(np.array(plant["x_final"]) - plant["goal"]).max() < start, plant
        assert summary["recording"]["dropped"] == 0, summary["recording"]
        bag = run_dir / "bag"
        assert check_structure(bag).ok
        with open_bag(bag) as b:
            counts = b.counts()
        expected = {f"{ns}/{t.lstrip('/')}": steps + 1 for t in GRAPH_TOPICS}
        assert counts == expected, counts  # its own topics only (also its own /clock)
    x1 = json.loads((tmp_path / "robot1" / "summary.json").read_text())["nodes"]["plant"]
    x2 = json.loads((tmp_path / "robot2" / "summary.json").read_text())["nodes"]["plant"]
    assert x1["x0"] != x2["x0"] and x1["x_final"] != x2["x_final"]
