"""Composition: nodes in one process on one executor give the same graph.

The container (``nh_bringup.container``) and ``./nh graph --compose`` put
nodes in one process; they still talk over their topics, so a lockstep run
must end in the state the in-process simulator computes, bit for bit as the
three-process graph, whichever nodes share a process.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from nh_bringup.graph import parse_compose
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph
from nh_bringup.params import closed_loop_config
from nh_experiments.closed_loop import simulate

T_FINAL = 2.0


@pytest.mark.parametrize("compose", [
    ["plant,kinematic_stabilizer,adaptive_tracker"],
    ["kinematic_stabilizer,adaptive_tracker"],
    ["plant,kinematic_stabilizer,adaptive_tracker,recorder"],
])
def test_composed_lockstep_equals_in_process(compose, tmp_path, domain_id: int) -> None:
    system = "car"
    params = CONFIG_DIR / f"{system}.yaml"
    overrides = [f"system:={system}", f"t_final:={T_FINAL}"]
    record = "recorder" in compose[0]
    run = GraphRun(system=system, run_dir=tmp_path, params_file=params, overrides=overrides,
                   record=record, quiet=True, timeout=240.0, domain_id=domain_id,
                   compose=parse_compose(compose))
    code, summary = run_graph(run)
    assert code == 0, json.dumps(summary, indent=1)
    composed = compose[0].split(",")
    assert len({summary["nodes"][n]["process"] for n in composed}) == 1, summary["nodes"]
    assert len({n["process"] for n in summary["nodes"].values()}) == len(run.processes())
    plant = summary["nodes"]["plant"]
    assert plant["steps"] == round(T_FINAL / 0.002)
    reference = simulate(closed_loop_config(params, overrides))
    np.testing.assert_allclose(plant["x_final"], reference.x_final, rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant["v_final"], reference.v_final, rtol=0, atol=1e-9)
    if record:
        assert summary["recording"]["dropped"] == 0, summary["recording"]
    for name in ("plant", "kinematic_stabilizer", "adaptive_tracker"):
        node = summary["nodes"][name]  # start-up frozen before spinning (GcPauses)
        assert node.get("gc_frozen_objects", 0) > 10_000, (name, node)


def test_compose_arguments_are_checked() -> None:
    for bad in ("plant", "plant,nobody", "plant,plant"):
        with pytest.raises(SystemExit, match="--compose"):
            parse_compose([bad])
    with pytest.raises(SystemExit, match="two groups"):
        parse_compose(["plant,kinematic_stabilizer", "kinematic_stabilizer,adaptive_tracker"])


def test_container_refuses_unknown_nodes() -> None:
    proc = subprocess.run([sys.executable, "-m", "nh_bringup.container", "plant", "nobody",
                           "--ros-args"], capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0
    assert "no node 'nobody'" in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, "-m", "nh_bringup.container"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0 and "usage: container" in proc.stderr, proc.stderr


def test_intra_process_delivery_changes_only_the_transport(tmp_path, domain_id: int) -> None:
    """The container's nodes hand their samples over in-process (the default on the
    runtime) or, with ``--no-intra-process``, over DDS: the same lockstep run bit for bit,
    and every node hears every message either way."""
    summaries = {}
    for flag in ("", "--no-intra-process"):
        files = {n: tmp_path / f"{n}{flag}.json" for n in
                 ("plant", "kinematic_stabilizer", "adaptive_tracker")}
        args = [a for n, f in files.items() for a in ("-p", f"{n}:summary_file:={f}")]
        proc = subprocess.run(
            [sys.executable, "-m", "nh_bringup.container", *files, *([flag] if flag else []),
             "--ros-args", "--params-file", str(CONFIG_DIR / "car.yaml"),
             "-p", "plant:mode:=lockstep", "-p", f"plant:t_final:={T_FINAL}", *args],
            capture_output=True, text=True, timeout=240,
            env={**os.environ, "ROS_DOMAIN_ID": str(domain_id), "NH_ROS_BACKEND": "dds"})
        assert proc.returncode == 0, proc.stderr[-3000:]
        summaries[flag] = {n: json.loads(f.read_text()) for n, f in files.items()}
    intra, dds = summaries[""], summaries["--no-intra-process"]
    assert intra["plant"]["steps"] == dds["plant"]["steps"] == round(T_FINAL / 0.002)
    assert intra["plant"]["x_final"] == dds["plant"]["x_final"]  # exact
    assert intra["plant"]["v_final"] == dds["plant"]["v_final"]
    counts = {"kinematic_stabilizer": ("published", "rejected_total", "unpaired", "last_rho"),
              "adaptive_tracker": ("commands", "rejected", "unpaired", "old_pairs")}
    for name, keys in counts.items():
        assert {k: intra[name][k] for k in keys} == {k: dds[name][k] for k in keys}, name
    assert intra["adaptive_tracker"]["commands"] >= intra["plant"]["steps"]  # one per state
    # the transport: state pair to both controllers, v_d to the tracker, effort to the plant
    steps = intra["plant"]["steps"]
    assert intra["plant"]["samples_in_process"] >= steps
    assert intra["kinematic_stabilizer"]["samples_in_process"] >= 2 * steps
    assert intra["adaptive_tracker"]["samples_in_process"] >= 3 * steps
    assert all("samples_in_process" not in s for s in dds.values()), dds
