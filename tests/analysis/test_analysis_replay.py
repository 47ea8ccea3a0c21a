"""Replay node (real processes over DDS): a lockstep bag's states replayed into a fresh
stabilizer node reproduce the recorded /desired_velocity bit for bit."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from dds_domains import node_env
from nh_analysis.run_data import load_run
from nh_analysis.run_params import RunParameters
from nh_bag.reader import open_bag

WAIT_S = 60.0


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=5)


@pytest.fixture
def ros(domain_id: int, monkeypatch: pytest.MonkeyPatch):
    """This process on the test's domain (the runtime, loopback only), for the listener."""
    for key, value in node_env(domain_id).items():
        if os.environ.get(key) != value:
            monkeypatch.setenv(key, value)
    from nh_dds_runtime.seam import rclpy

    rclpy.init(args=[], domain_id=domain_id)
    try:
        yield rclpy
    finally:
        rclpy.try_shutdown()


def test_replay_into_a_fresh_stabilizer_reproduces_v_d(graph_bag: Path, tmp_path: Path,
                                                       domain_id: int, ros) -> None:
    from nh_dds_runtime.seam import HistoryPolicy, Node, QoSProfile, import_message

    with open_bag(graph_bag) as bag:
        params = RunParameters.from_metadata(bag.metadata())
    params_file = tmp_path / "params.yaml"
    params_file.write_text(params.params_yaml())  # the stabilizer as it ran in the bag
    env = node_env(domain_id)
    stab = subprocess.Popen(
        [sys.executable, "-m", "nh_kinematic_stabilizer.stabilizer_node", "--ros-args",
         "--params-file", str(params_file), "-p", f"summary_file:={tmp_path / 'stab.json'}"],
        env=env, stdout=open(tmp_path / "stab.log", "w"), stderr=subprocess.STDOUT)  # noqa: SIM115
    replay = None
    node = None
    try:
        Reduced = import_message("nh_msgs/msg/ReducedVelocityStamped")
        node = Node("replay_test_listener")
        got: list = []
        node.create_subscription(
            Reduced, "/desired_velocity",
            lambda m: got.append((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                                  np.array(m.v_d), np.array(m.vdot_d), m.rho)),
            QoSProfile(depth=10000, history=HistoryPolicy.KEEP_ALL))
        deadline = time.monotonic() + WAIT_S
        while node.count_publishers("/desired_velocity") < 1:  # the stabilizer is up
            assert stab.poll() is None, (tmp_path / "stab.log").read_text()
            assert time.monotonic() < deadline, "stabilizer never appeared"
            ros.spin_once(node, timeout_sec=0.1)
        replay = subprocess.Popen(
            [sys.executable, "-m", "nh_bringup.replay_node", "--ros-args",
             "-p", f"bag:={graph_bag}", "-p", "rate:=0.0", "-p", "wait_for_subscribers:=1",
             "-p", "flow_topic:=/desired_velocity", "-p", "startup_delay:=1.0",
             "-p", f"summary_file:={tmp_path / 'replay.json'}"],
            env=env, stdout=open(tmp_path / "replay.log", "w"), stderr=subprocess.STDOUT)  # noqa: SIM115
        recorded = load_run(graph_bag).desired
        while len(got) < recorded.stamp_ns.size and time.monotonic() < deadline:
            ros.spin_once(node, timeout_sec=0.05)
            if replay.poll() is not None and replay.returncode != 0:
                break
        assert replay.wait(timeout=30) == 0, (tmp_path / "replay.log").read_text()
    finally:
        if replay is not None:
            _stop(replay)
        _stop(stab)
        if node is not None:
            node.destroy_node()
    summary = json.loads((tmp_path / "replay.json").read_text())
    assert summary["completed"] and summary["flow_timeouts"] == 0, summary
    assert summary["published"] == {"/clock": 1001, "/joint_states": 1001, "/odom": 1001}
    stamps = [g[0] for g in got]
    assert stamps == recorded.stamp_ns.tolist()  # every stamp, in order, nothing lost
    assert np.array_equal(np.array([g[1] for g in got]), recorded.v_d)  # bit-equal v_d
    assert np.array_equal(np.array([g[2] for g in got]), recorded.vdot_d)
    assert np.array_equal(np.array([g[3] for g in got]), recorded.rho)
