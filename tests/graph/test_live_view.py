"""The live view: ``./nh graph --live`` serves the graph over the Foxglove WebSocket protocol.

A WebSocket client (websocket-client, subprotocol ``foxglove.sdk.v1``, the protocol that
Foxglove and Lichtblick speak) connects to the bridge of a running realtime graph on
127.0.0.1, finds every graph topic advertised with the bag's ``ros2msg`` schema and the
``cdr`` encoding, subscribes to ``/joint_states`` and ``/odom`` and decodes the frames
(rosbags' own CDR reader): the robot's joints and pose, moving. The bridge's own
summary says what it cost. The shipped Foxglove layout refers to topics that exist.
"""

from __future__ import annotations

import json
import os
import re
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from dds_domains import claim_domain
from nh_bringup.topic_schemas import definition_source
from nh_kinematics.graph_topics import GRAPH_TOPICS, resolve

websocket = pytest.importorskip("websocket")
LAYOUT = (Path(__file__).resolve().parents[2] / "src" / "nh_bringup" / "foxglove"
          / "nh_stabilization_layout.json")


def _port_from_log(log: Path, deadline: float) -> int:
    while time.monotonic() < deadline:
        if log.exists():
            m = re.search(r"ws://127\.0\.0\.1:(\d+)", log.read_text(errors="replace"))
            if m:
                return int(m.group(1))
        time.sleep(0.1)
    raise AssertionError(f"the bridge never said where it listens:\n{log.read_text()}")


def test_graph_live_view_serves_decodable_frames(tmp_path) -> None:
    from rosbags.typesys import Stores, get_typestore

    did, fd = claim_domain(os.getpid() * 3 + 23)
    run_dir = tmp_path / "run"
    graph = subprocess.Popen(
        [sys.executable, "-m", "nh_bringup.graph", "--system", "two_wheel", "--mode",
         "realtime", "--t-final", "8", "--live", "--live-port", "0", "--run-dir",
         str(run_dir), "--domain-id", str(did), "--quiet", "--timeout", "200"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    frames: dict[str, list[tuple[int, bytes]]] = {"/joint_states": [], "/odom": []}
    try:
        port = _port_from_log(run_dir / "foxglove_bridge.log", time.monotonic() + 60)
        ws = websocket.create_connection(f"ws://127.0.0.1:{port}", timeout=20,
                                         subprotocols=["foxglove.sdk.v1"])
        channels: dict[str, dict] = {}
        deadline = time.monotonic() + 20
        while len(channels) < len(GRAPH_TOPICS) and time.monotonic() < deadline:
            msg = ws.recv()
            if isinstance(msg, str):
                op = json.loads(msg)
                if op.get("op") == "advertise":
                    channels.update({c["topic"]: c for c in op["channels"]})
        assert set(channels) == set(map(resolve, GRAPH_TOPICS)), channels.keys()
        schemas = definition_source("dds")
        for name, type_name in GRAPH_TOPICS.items():
            c = channels[resolve(name)]
            assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == (
                "cdr", "ros2msg", type_name), c
            assert c["schema"] == schemas(type_name)[0]  # the bag's schema text
        subs = {1: "/joint_states", 2: "/odom"}
        ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": sid, "channelId": channels[topic]["id"]} for sid, topic in subs.items()]}))
        deadline = time.monotonic() + 30
        while min(len(v) for v in frames.values()) < 30 and time.monotonic() < deadline:
            msg = ws.recv()
            if isinstance(msg, bytes) and msg[0] == 0x01:  # Message Data
                sid, stamp = struct.unpack_from("<IQ", msg, 1)
                frames[subs[sid]].append((stamp, msg[13:]))
        ws.close()
    finally:
        out = graph.communicate(timeout=200)[0]
        os.close(fd)
    assert graph.returncode == 0, out
    store = get_typestore(Stores.ROS2_JAZZY)
    js = [store.deserialize_cdr(data, "sensor_msgs/msg/JointState")
          for _, data in frames["/joint_states"]]
    assert len(js) >= 20, {k: len(v) for k, v in frames.items()}
    assert list(js[0].name) == ["right_wheel_joint", "left_wheel_joint"]
    odom = [store.deserialize_cdr(data, "nav_msgs/msg/Odometry") for _, data in frames["/odom"]]
    assert odom[0].header.frame_id == "odom" and odom[0].child_frame_id == "base_link"
    first, last = odom[0].pose.pose.position, odom[-1].pose.pose.position
    assert (first.x, first.y) != (last.x, last.y), "the robot did not move"
    # sampled at max_rate (30 Hz default) per topic: no 500 Hz firehose to the viewer
    stamps = [s for s, _ in frames["/odom"]]
    rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) * 1e-9)
    assert 10 < rate < 40, rate
    bridge = json.loads((run_dir / "foxglove_bridge.summary.json").read_text())
    assert bridge["clients"] == 1 and bridge["sent"]["/joint_states"] >= 20, bridge


def test_shipped_layout_refers_to_graph_topics() -> None:
    layout = json.loads(LAYOUT.read_text())
    text = json.dumps(layout)
    topics = set(re.findall(r"(/[a-z_]+(?:/[a-z_]+)?)\.", text)) | set(
        re.findall(r'"topic": "([^"]+)"', text))
    graph = set(map(resolve, GRAPH_TOPICS))
    used = {t for t in topics if t.startswith("/") and t.count("/") <= 2}
    assert {"/desired_velocity", "/adaptive_tracker/diagnostics", "/odom"} <= used, used
    assert used <= graph | {"/tf"}, used - graph


def test_bridge_listens_on_loopback_only_by_default() -> None:
    from nh_node_tools.schema import load_schema

    assert load_schema("foxglove_bridge")["address"].default_value == "127.0.0.1"

