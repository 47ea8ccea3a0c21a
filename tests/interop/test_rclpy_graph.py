"""The unchanged node code on real rclpy: lockstep equals the in-process simulator.

Each run starts the nodes as separate processes through the graph runner with
``backends`` choosing real rclpy (rmw_cyclonedds_cpp) or the project's runtime
per node. Lockstep results are deterministic, so every backend mix must end in
the state the in-process simulator computes (1e-9): the graph, on either
backend, adds nothing but transport. Realtime on rclpy must converge.
"""

from __future__ import annotations

import numpy as np
import pytest
from nh_bringup.graph_config import CONFIG_DIR, NODES, GraphRun
from nh_bringup.params import closed_loop_config
from nh_experiments.closed_loop import simulate

T_FINAL = 3.0
NODE_NAMES = [name for name, _ in NODES]


def _run(ros2, tmp_path, system: str, backends: dict[str, str], overrides: list[str],
         record: bool = False, compose: list[list[str]] | None = None) -> dict:
    params = CONFIG_DIR / f"{system}.yaml"
    run = GraphRun(system=system, run_dir=tmp_path, params_file=params,
                   overrides=[f"system:={system}", *overrides], record=record, quiet=True,
                   timeout=300.0, domain_id=ros2.domain, backends=backends,
                   compose=compose or [])
    return ros2.run_graph(run)


def _assert_equals_simulator(summary: dict, system: str, overrides: list[str]) -> None:
    plant = summary["nodes"]["plant"]
    assert plant["steps"] == round(T_FINAL / 0.002)
    assert plant["rejected_commands"] == 0
    params = CONFIG_DIR / f"{system}.yaml"
    reference = simulate(closed_loop_config(params, [f"system:={system}", *overrides]))
    np.testing.assert_allclose(plant["x_final"], reference.x_final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant["v_final"], reference.v_final, rtol=0, atol=1e-9)
    assert np.linalg.norm(np.array(plant["x_final"]) - reference.x[0]) > 1e-3


@pytest.mark.parametrize("system", ["two_wheel", "car", "hopping", "space"])
def test_lockstep_on_rclpy_equals_in_process(ros2, tmp_path, system: str) -> None:
    overrides = [f"t_final:={T_FINAL}"]
    summary = _run(ros2, tmp_path, system, dict.fromkeys(NODE_NAMES, "rclpy"), overrides)
    for name in NODE_NAMES:
        assert summary["nodes"][name]["backend"] == "rclpy", summary["nodes"][name]
    _assert_equals_simulator(summary, system, overrides)


@pytest.mark.parametrize("alone", NODE_NAMES)
@pytest.mark.parametrize("others", ["rclpy", "dds"])
def test_mixed_backends_give_the_same_lockstep_run(ros2, tmp_path, alone: str,
                                                   others: str) -> None:
    """Each node alone on the other backend (custom nh_msgs types cross backends)."""
    other = "dds" if others == "rclpy" else "rclpy"
    backends = {name: (other if name == alone else others) for name in NODE_NAMES}
    overrides = [f"t_final:={T_FINAL}"]
    summary = _run(ros2, tmp_path, "car", backends, overrides)
    for name in NODE_NAMES:
        assert summary["nodes"][name]["backend"] == backends[name]
    _assert_equals_simulator(summary, "car", overrides)


def test_recorded_lockstep_run_on_rclpy(ros2, tmp_path) -> None:
    """The recorder beside rclpy nodes: every published message is in the bag."""
    backends = dict.fromkeys(NODE_NAMES, "rclpy")
    summary = _run(ros2, tmp_path, "two_wheel", backends, ["t_final:=1.0"], record=True)
    assert summary["recording"]["dropped"] == 0, summary["recording"]
    assert summary["nodes"]["recorder"]["recorded"] > 6 * 400


def test_realtime_on_rclpy_converges(ros2, tmp_path) -> None:
    backends = dict.fromkeys(NODE_NAMES, "rclpy")
    summary = _run(ros2, tmp_path, "two_wheel", backends, ["mode:=realtime", "t_final:=30.0"])
    plant = summary["nodes"]["plant"]
    start = np.array(plant["x0"]) - np.array(plant["goal"])
    err = np.array(plant["x_final"]) - np.array(plant["goal"])
    # In-process the paper's gains take the two-wheel robot from 1 m to 2e-3 in 25 s;
    # real rclpy in realtime on a loaded 2-core machine loses many periods (late
    # commands) and lags far behind that, but it must keep converging, not diverge.
    assert np.abs(err).max() < 0.5 * np.abs(start).max(), plant
    assert plant["commands_received"] > 0.25 * plant["steps"], plant


def test_composed_lockstep_on_rclpy_equals_in_process(ros2, tmp_path) -> None:
    """The container on real rclpy: three nodes, one process, one rclpy executor."""
    backends = dict.fromkeys(NODE_NAMES, "rclpy")
    overrides = [f"t_final:={T_FINAL}"]
    summary = _run(ros2, tmp_path, "space", backends, overrides, compose=[NODE_NAMES])
    assert len({n["process"] for n in summary["nodes"].values()}) == 1
    _assert_equals_simulator(summary, "space", overrides)


def test_runtime_container_beside_an_rclpy_plant(ros2, tmp_path) -> None:
    """The robot layout across backends: the runtime's container of the two controllers
    (v_d handed over in-process, its writers ignoring their own participant) and the
    plant on real rclpy (rmw_cyclonedds): the state and the effort cross over DDS."""
    controllers = ["kinematic_stabilizer", "adaptive_tracker"]
    backends = {name: ("dds" if name in controllers else "rclpy") for name in NODE_NAMES}
    overrides = [f"t_final:={T_FINAL}"]
    summary = _run(ros2, tmp_path, "car", backends, overrides, record=True,
                   compose=[controllers])
    nodes = summary["nodes"]
    assert nodes["plant"]["backend"] == "rclpy"
    assert nodes["kinematic_stabilizer"]["process"] == nodes["adaptive_tracker"]["process"]
    steps = nodes["plant"]["steps"]
    assert nodes["adaptive_tracker"]["samples_in_process"] >= steps  # v_d, not over DDS
    assert summary["recording"]["dropped"] == 0, summary["recording"]  # a recorder apart
    _assert_equals_simulator(summary, "car", overrides)
