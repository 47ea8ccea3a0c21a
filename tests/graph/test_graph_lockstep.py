"""The three-process node graph in lockstep equals the in-process simulator.

Each run starts plant, stabilizer and tracker as separate processes talking
over DDS (the ROS-free runtime here), from the shipped params file of each
system, and compares the plant's final state with `closed_loop.simulate` for
the same parameters. Equality to 1e-9 shows that the graph adds nothing but
transport: the convergence claims tested in-process hold for the graph.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph
from nh_bringup.params import closed_loop_config
from nh_experiments.closed_loop import simulate

T_FINAL = 3.0


@pytest.mark.parametrize("system", ["two_wheel", "car", "hopping", "space"])
def test_lockstep_graph_equals_in_process(system: str, tmp_path, domain_id: int) -> None:
    summary = _graph_equals_in_process(system, [], tmp_path, domain_id)
    assert summary["nodes"]["plant"]["core"] == "python"  # the default core


@pytest.mark.parametrize("system", ["car", "space"])
def test_lockstep_graph_with_compiled_cores_equals_in_process(system: str, tmp_path,
                                                              domain_id: int) -> None:
    """``core: compiled`` in the plant and the stabilizer: the same run to 1e-9."""
    pytest.importorskip("numba")
    summary = _graph_equals_in_process(
        system, ["plant:core:=compiled", "kinematic_stabilizer:core:=compiled"], tmp_path,
        domain_id)
    assert summary["nodes"]["plant"]["core"] == "compiled"
    assert summary["nodes"]["kinematic_stabilizer"]["core"] == "compiled"


def _graph_equals_in_process(system: str, extra: list[str], tmp_path,
                             domain_id: int) -> dict:
    params = CONFIG_DIR / f"{system}.yaml"
    overrides = [f"system:={system}", f"t_final:={T_FINAL}", *extra]
    run = GraphRun(system=system, run_dir=tmp_path, params_file=params, overrides=overrides,
                   record=False, quiet=True, timeout=240.0,
                   domain_id=domain_id)
    code, summary = run_graph(run)
    assert code == 0, json.dumps(summary, indent=1)
    plant = summary["nodes"]["plant"]
    assert plant["steps"] == round(T_FINAL / 0.002)
    assert plant["rejected_commands"] == 0
    reference = simulate(closed_loop_config(params, overrides))
    np.testing.assert_allclose(plant["x_final"], reference.x_final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant["v_final"], reference.v_final, rtol=0, atol=1e-9)
    # It moved: the comparison is not between two idle robots.
    assert np.linalg.norm(np.array(plant["x_final"]) - reference.x[0]) > 1e-3
    return summary
