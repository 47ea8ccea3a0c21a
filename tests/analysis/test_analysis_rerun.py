"""Offline re-run: an unchanged controller reproduces a lockstep bag; a changed one differs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from nh_analysis.node_config import ConfigError
from nh_analysis.rerun import apply_changes, main, rerun
from nh_analysis.run_data import load_run
from nh_analysis.run_params import RunParameters

TOL = 1e-12


@pytest.fixture(scope="module")
def run(graph_bag: Path):
    return load_run(graph_bag)


def _by_name(result) -> dict:
    return {c.quantity: c for c in result.comparisons}


def test_unchanged_rerun_reproduces_the_recording(run) -> None:
    result = rerun(run)
    assert result.states == 1001 and not result.changes
    got = _by_name(result)
    expected = {"v_d[u]", "v_d[omega]", "vdot_d[u]", "vdot_d[omega]", "rho", "z1", "z2", "z3",
                "effort[right_wheel_joint]", "effort[left_wheel_joint]", "force[u]",
                "norm |A|", "command[right_wheel_joint]", "command[left_wheel_joint]"}
    assert expected <= set(got)
    for c in result.comparisons:
        assert c.matched == 1001 and c.unmatched == 0, c
        assert c.max_abs_diff <= TOL and c.rms_diff <= TOL, c
    assert got["effort[right_wheel_joint]"].max_abs_recorded > 1.0  # compared real signals
    assert result.status_mismatches == 0
    # the same arrays, not just small statistics: v_d per stamp, bit for bit
    new = np.array([d.v_d for d in result.desired])
    assert np.array_equal(new, run.desired.v_d)


def test_changed_tracker_gain_changes_efforts_not_v_d(run) -> None:
    params, changes = apply_changes(run.params, None, ["tracker.k=20"])
    assert changes == [f"adaptive_tracker.k: {run.tracker.gains.k} -> 20"]
    got = _by_name(rerun(run, params, changes))
    assert got["v_d[u]"].max_abs_diff == 0.0  # the stabilizer is unchanged
    assert got["effort[right_wheel_joint]"].max_abs_diff > 1e-3


def test_changed_law_changes_v_d(run) -> None:
    params, changes = apply_changes(run.params, "smooth_time_varying", ["eps=0.01"])
    assert any(c.startswith("kinematic_stabilizer.law") for c in changes)
    assert any(c.startswith("kinematic_stabilizer.eps") for c in changes)
    got = _by_name(rerun(run, params, changes))
    assert got["v_d[u]"].max_abs_diff > 1e-3
    assert got["z1"].max_abs_diff == 0.0  # same states, same chart


def test_parameter_changes_are_validated(run) -> None:
    with pytest.raises(ConfigError, match="not declared"):
        apply_changes(run.params, None, ["no_such_parameter=1"])
    with pytest.raises(ConfigError, match="neither a stabilizer law"):
        apply_changes(run.params, "bogus", [])
    with pytest.raises(ConfigError, match="system cannot be changed"):
        apply_changes(run.params, None, ["system=car"])
    params, _ = apply_changes(run.params, None, ["adaptive_tracker:k=7", "law=proportional"])
    assert params.node("adaptive_tracker")["k"] == 7
    assert params.node("adaptive_tracker")["law"] == "proportional"
    assert "law" not in params.node("kinematic_stabilizer")


def test_cli_check_and_json(graph_bag: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "rerun.json"
    main([str(graph_bag), "--check", "1e-12", "--json", str(out)])
    text = capsys.readouterr().out
    assert "changes: none" in text and "overall max |diff| 0.000e+00" in text
    doc = json.loads(out.read_text())
    assert doc["states"] == 1001 and all(c["max_abs_diff"] == 0 for c in doc["comparisons"])
    with pytest.raises(SystemExit) as exc:
        main([str(graph_bag), "-p", "beta=30", "--check", "1e-12"])
    assert exc.value.code == 1


def test_stored_overrides_resolve_like_the_nodes() -> None:
    meta = {"system": "car",
            "parameters./**.ros__parameters.system": "car",
            "parameters.adaptive_tracker.ros__parameters.k": "100.0",
            "parameters.adaptive_tracker.ros__parameters.kinematics.l": "0.5",
            "overrides": json.dumps(["system:=car", "k:=30", "kinematic_stabilizer:eps:=0.01"])}
    p = RunParameters.from_metadata(meta)
    trk, stab = p.node("adaptive_tracker"), p.node("kinematic_stabilizer")
    assert trk["k"] == 30 and trk["kinematics.l"] == 0.5  # overrides beat the node section
    assert stab["eps"] == 0.01 and "eps" not in trk  # node-scoped override
    assert p.system == "car"
    assert "kinematics:\n      l: 0.5" in p.params_yaml()
