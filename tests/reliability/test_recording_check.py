"""The recording check counts per publisher, and a poisoned bag is reported.

A recorded realtime graph (the graph runner: plant, stabilizer, tracker, recorder) runs
while ``hostile_publisher.py foreign`` -- a separate process -- publishes valid
/adaptive_tracker/diagnostics (a second "tracker") and /odom samples that are valid CDR
but not UTF-8. Before, the foreign messages were subtracted from the node's count
(``dropped`` negative, a real drop masked, exit 0). Now:

- the recorder counts per writer GUID (``per_publisher``), each node lists its writers'
  GUIDs (``publisher_gids``), so ``dropped`` is the node's own messages only (0 here)
  and the foreign writer's are listed (``foreign_publishers``) with their exact count;
- the recorder writes the undecodable samples as received (rosbag2 records raw bytes)
  and counts them (``undecodable``); ``nh_bag.check`` decodes every message and reports
  them (``undecodable`` error);
- the runner exits 1 with one line, ``FAILED: recording check: ...``.
"""

from __future__ import annotations

import time

import pytest
from nh_bag.check import check_structure
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_summary import recording_check, recording_problem
from nh_bringup.graph_supervisor import run_graph
from test_hostile_inputs import _warn_wall, finish, hostile


def test_foreign_publisher_and_undecodable_samples_are_flagged(domain_id, tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id))
    proc = hostile("foreign", 3.0, 20.0)
    run = GraphRun(system="two_wheel", run_dir=tmp_path, params_file=CONFIG_DIR / "two_wheel.yaml",
                   overrides=["system:=two_wheel", "mode:=realtime", "t_final:=8.0"],
                   record=True, quiet=True, timeout=240.0, domain_id=domain_id)
    t0 = time.monotonic()
    code, summary = run_graph(run)
    wall = time.monotonic() - t0
    times = finish(proc)
    sent = int(times["done"])
    rec = summary["recording"]
    warned = _warn_wall((tmp_path / "recorder.log").read_text(), "does not decode")
    print(f"\n{sent} foreign diagnostics + {sent} undecodable /odom: exit {code}, "
          f"{summary.get('failure')}; reported at the end of the run ({wall:.1f} s); the "
          f"recorder warned {warned - times['start']:.3f} s after the first was sent")
    assert warned - times["start"] < 1.0
    assert sent >= 20
    assert code == 1 and summary["failure"].startswith("recording check: "), summary
    assert all(row["dropped"] == 0 for row in rec["per_topic"].values()), rec
    diag = rec["per_topic"]["/adaptive_tracker/diagnostics"]
    assert diag["recorded"] == diag["published"] + sent, diag  # the old check: -sent
    assert list(diag["foreign"].values()) == [sent], diag
    assert list(rec["per_topic"]["/odom"]["foreign"].values()) == [sent]
    assert rec["undecodable"] == {"/odom": sent}, rec
    assert "undecodable messages recorded" in summary["failure"]
    report = check_structure(tmp_path / "bag")
    hits = [f for f in report.errors() if f.kind == "undecodable"]
    assert len(hits) == 1 and f"{sent} of " in hits[0].message and "/odom" in hits[0].message


def _nodes(gid_plant="aa", gid_tracker="bb") -> dict:
    return {
        "plant": {"mode": "realtime", "states_published": 100,
                  "publisher_gids": {"/joint_states": [gid_plant], "/odom": [gid_plant + "1"]}},
        "kinematic_stabilizer": {"published_total": 100},
        "adaptive_tracker": {"commands": 100, "diagnostics_published": 100,
                             "publisher_gids": {"/adaptive_tracker/diagnostics": [gid_tracker]}},
        "recorder": {"per_publisher": {
            "/joint_states": {"aa": 90, "cc": 50},  # 10 of the plant's lost, 50 foreign
            "/adaptive_tracker/diagnostics": {"bb": 100}}},
    }


def test_a_drop_is_not_masked_by_another_publisher() -> None:
    recorded = {"/joint_states": 140, "/odom": 100, "/desired_velocity": 100,
                "/effort_controller/commands": 100, "/adaptive_tracker/diagnostics": 100}
    check = recording_check(_nodes(), recorded)
    js = check["per_topic"]["/joint_states"]
    assert js["dropped"] == 10 and js["foreign"] == {"cc": 50}  # old check: -40
    assert check["dropped"] == 10 and not check["ok"]
    problem = recording_problem(check)
    assert "'/joint_states': 10" in problem and "50 messages on /joint_states" in problem
    # no per-publisher data (rclpy): totals, and a second publisher is flagged
    nodes = _nodes()
    nodes["recorder"] = {"publishers_seen": {"/joint_states": 2}}
    check = recording_check(nodes, recorded)
    assert check["unattributed"] == ["/joint_states"] and not check["ok"]


@pytest.mark.parametrize("lossy", [False, True])
def test_best_effort_drops_are_reported_not_failed(lossy: bool) -> None:
    nodes = _nodes()
    nodes["recorder"]["per_publisher"]["/joint_states"] = {"aa": 90}
    recorded = {"/joint_states": 90, "/odom": 100, "/desired_velocity": 100,
                "/effort_controller/commands": 100, "/adaptive_tracker/diagnostics": 100}
    check = recording_check(nodes, recorded)
    assert check["dropped"] == 10
    assert (recording_problem(check, allow_drops=lossy) is None) == lossy
