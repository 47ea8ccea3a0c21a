"""A recorded graph run is a rosbag2 bag directory that independent readers agree on.

One short lockstep run with the recorder; then the bag directory (``metadata.yaml`` +
``bag_0.mcap``) is checked structurally (magic, CRCs, summary, indexes, statistics,
metadata.yaml against the file) and read back message for message by rosbags' rosbag2
reader (given the directory, as ``ros2 bag`` is) and by mcap + mcap-ros2-support, and
both must equal what the nodes say they published (nothing dropped). The offered QoS
and the publish times are what rosbag2 stores: each publisher's profile, the source
timestamp. A best_effort realtime graph is recorded too, and a publisher that joins
late with another QoS. Foxglove's TypeScript readers (Node.js) decode the bag as well.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from dds_domains import claim_domain
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from nh_bag.check import check_structure
from nh_bag.message_definition import types_from_schema
from nh_bag.reader import open_bag
from nh_bringup.graph_config import CONFIG_DIR, GraphRun
from nh_bringup.graph_supervisor import run_graph
from nh_kinematics.graph_topics import GRAPH_TOPICS, resolve
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    did, fd = claim_domain(os.getpid() * 3 + 5)
    run_dir = tmp_path_factory.mktemp("rec")
    params = CONFIG_DIR / "two_wheel.yaml"
    run = GraphRun(system="two_wheel", run_dir=run_dir, params_file=params,
                   overrides=["system:=two_wheel", "t_final:=2.0", "seed:=7"], record=True,
                   quiet=True, timeout=240.0, domain_id=did)
    try:
        code, summary = run_graph(run)
    finally:
        os.close(fd)
    assert code == 0, summary
    return run_dir / "bag", summary


def test_nothing_published_is_lost(recorded_run) -> None:
    _, summary = recorded_run
    rec = summary["recording"]
    assert rec["dropped"] == 0, rec
    for topic in map(resolve, GRAPH_TOPICS):
        assert rec["per_topic"][topic]["recorded"] == 1001, (topic, rec["per_topic"][topic])


def test_structure_is_valid(recorded_run) -> None:
    path, _ = recorded_run
    report = check_structure(path)
    assert report.ok, str(report)


def test_two_independent_readers_agree_message_for_message(recorded_run) -> None:
    path, _ = recorded_run
    store = get_typestore(Stores.ROS2_JAZZY)
    ours = open_bag(path)
    assert not ours.damage
    # rosbags: raw CDR per topic, deserialised with its own Jazzy store (plus our schemas).
    with Reader(path) as reader:
        for conn in reader.connections:
            if conn.msgtype.startswith("nh_msgs/"):  # self-describing: types from the schema
                types = types_from_schema(conn.msgtype, "ros2msg", conn.msgdef.data)
                store.register({k: v for k, v in types.items() if k not in store.fielddefs})
        by_rosbags = [(c.topic, t, store.deserialize_cdr(raw, c.msgtype))
                      for c, t, raw in reader.messages()]
    mcap_file = path / "bag_0.mcap"
    by_mcap = [(m.channel.topic, m.log_time_ns, m.ros_msg)
               for m in read_ros2_messages(str(mcap_file))]
    assert len(by_rosbags) == len(by_mcap) == sum(ours.counts().values()) == 6 * 1001
    key = lambda item: (item[1], item[0])  # noqa: E731
    for (ta, la, ma), (tb, lb, mb) in zip(sorted(by_rosbags, key=key), sorted(by_mcap, key=key),
                                          strict=True):
        assert (ta, la) == (tb, lb)
        if ta == "/joint_states":
            assert list(ma.name) == list(mb.name)
            np.testing.assert_array_equal(ma.position, mb.position)
            np.testing.assert_array_equal(ma.velocity, mb.velocity)
            assert ma.header.stamp.sec == mb.header.stamp.sec
            assert ma.header.stamp.nanosec == mb.header.stamp.nanosec
        elif ta == "/desired_velocity":
            np.testing.assert_array_equal(ma.v_d, mb.v_d)
            np.testing.assert_array_equal(ma.vdot_d, mb.vdot_d)
            assert ma.rho == mb.rho
        elif ta == "/effort_controller/commands":
            np.testing.assert_array_equal(ma.data, mb.data)


def test_run_parameters_are_stored_in_the_file(recorded_run) -> None:
    path, _ = recorded_run
    meta = open_bag(path).metadata()
    assert meta["system"] == "two_wheel"
    assert "software_version" in meta
    flat = " ".join(f"{k}={v}" for k, v in meta.items())
    assert "initial_state" in flat and "seed:=7" in flat and "k" in flat


def test_bag_directory_is_what_ros2_bag_record_writes(recorded_run) -> None:
    path, summary = recorded_run
    assert sorted(p.name for p in path.iterdir()) == ["bag_0.mcap", "metadata.yaml"]
    assert summary["bag"] == str(path)
    # summaries, logs and parameters stay beside the bag, not inside it
    assert (path.parent / "summary.json").is_file() and (path.parent / "plant.log").is_file()
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["relative_file_paths"] == ["bag_0.mcap"]
    assert meta["files"][0]["path"] == "bag_0.mcap"
    assert meta["files"][0]["message_count"] == meta["message_count"] == 6 * 1001
    assert meta["duration"]["nanoseconds"] == meta["files"][0]["duration"]["nanoseconds"] > 0
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts == dict.fromkeys(map(resolve, GRAPH_TOPICS), 1001)
    # the project's tools take the bag directory, the run directory or the file
    for where in (path, path.parent, path / "bag_0.mcap"):
        assert sum(open_bag(where).counts().values()) == 6 * 1001, where


def test_offered_qos_is_each_publishers_profile(recorded_run) -> None:
    path, _ = recorded_run
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    offered = {t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
               for t in meta["topics_with_message_count"]}
    for topic, profiles in offered.items():
        assert len(profiles) == 1, (topic, profiles)  # one publisher each
        profile = profiles[0]
        assert profile["reliability"] == "reliable" and profile["durability"] == "volatile"
        assert profile["history"] == "keep_last"
        # /clock: the plant's depth-10 publisher; the graph topics: qos_depth (100)
        assert profile["depth"] == (10 if topic == "/clock" else 100), (topic, profile)
    with open(path / "bag_0.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    for channel in summary.channels.values():
        listed = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert listed == offered[channel.topic], channel.topic
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")


def test_publish_time_is_the_source_timestamp(recorded_run) -> None:
    path, _ = recorded_run
    with open(path / "bag_0.mcap", "rb") as f:
        delays = np.array([m.log_time - m.publish_time
                           for _, _, m in make_reader(f).iter_messages()])
    assert delays.size == 6 * 1001
    # sent before received, on this machine's one clock; never the same instant
    assert (delays > 0).all(), delays.min()
    assert np.median(delays) < 50e6, np.median(delays)  # ns: loopback DDS latency


def test_best_effort_graph_is_recorded(tmp_path) -> None:
    """qos_reliability:=best_effort: the recorder requests best_effort (a reliable
    subscription would never match), the plant starts, every topic is in the bag."""
    did, fd = claim_domain(os.getpid() * 3 + 11)
    run = GraphRun(system="two_wheel", run_dir=tmp_path, params_file=CONFIG_DIR / "two_wheel.yaml",
                   overrides=["system:=two_wheel", "mode:=realtime", "t_final:=2.0",
                              "qos_reliability:=best_effort"],
                   record=True, quiet=True, timeout=240.0, domain_id=did)
    try:
        code, summary = run_graph(run)
    finally:
        os.close(fd)
    assert code == 0, summary
    plant = summary["nodes"]["plant"]
    assert plant["steps"] > 500, plant
    rec = summary["nodes"]["recorder"]
    assert set(rec["requested_qos"].values()) == {"best_effort/volatile"}, rec
    assert "/clock" not in rec["requested_qos"]  # realtime: no /clock publisher
    meta = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())
    topics = meta["rosbag2_bagfile_information"]["topics_with_message_count"]
    assert {t["topic_metadata"]["name"] for t in topics} == set(
        map(resolve, GRAPH_TOPICS)) - {"/clock"}
    for t in topics:
        assert t["message_count"] > 0.5 * plant["steps"], t
        assert [p["reliability"] for p in t["topic_metadata"]["offered_qos_profiles"]] == [
            "best_effort"]
    assert check_structure(tmp_path / "bag").ok


def test_late_publisher_with_another_qos_is_recorded(tmp_path, domain_id) -> None:
    """A best_effort publisher joining a topic recorded reliable: the recorder subscribes
    again (best_effort matches both), keeps every message of both publishers once, and
    stores both offered profiles."""
    from nh_dds_runtime.seam import Node, QoSProfile, ReliabilityPolicy, import_message, rclpy

    bag = tmp_path / "bag"
    summary_file = tmp_path / "recorder.summary.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "nh_bringup.recorder_node", "--ros-args",
         "-p", f"bag_path:={bag}", "-p", f"summary_file:={summary_file}"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    rclpy.init(args=[], domain_id=domain_id)
    try:
        node = Node("late_publishers")
        array = import_message("std_msgs/msg/Float64MultiArray")
        topic = "effort_controller/commands"

        def wait_matched(pub) -> None:
            deadline = time.monotonic() + 30.0
            while pub.get_subscription_count() < 1:
                assert time.monotonic() < deadline and proc.poll() is None, "no recorder"
                time.sleep(0.02)

        def burst(pub, tag: float, n: int) -> None:
            for i in range(n):
                pub.publish(array(data=[tag, float(i)]))
                time.sleep(0.002)

        reliable = node.create_publisher(array, topic, QoSProfile(depth=50))
        wait_matched(reliable)
        time.sleep(0.3)
        burst(reliable, 1.0, 50)
        best_effort = node.create_publisher(
            array, topic, QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT))
        wait_matched(best_effort)
        time.sleep(0.5)  # the old subscription is still in its overlap second
        for i in range(50):
            reliable.publish(array(data=[2.0, float(i)]))
            best_effort.publish(array(data=[3.0, float(i)]))
            time.sleep(0.002)
        time.sleep(1.5)  # past the overlap: only the new subscription is left
        burst(reliable, 4.0, 20)
        burst(best_effort, 5.0, 20)
        time.sleep(0.5)
        node.destroy_node()
    finally:
        rclpy.try_shutdown()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert "subscribing again with best_effort/volatile" in out, out
    summary = json.loads(summary_file.read_text())
    assert summary["resubscribed"] == {"/effort_controller/commands": 1}, summary
    with open_bag(bag) as b:
        got = [tuple(b.deserialize(m.data, m.type_name).data)
               for m in b.messages(["/effort_controller/commands"])]
    tags = Counter(tag for tag, _ in got)
    # loopback best_effort loses nothing here; every message exactly once
    assert len(set(got)) == len(got), "a message was written twice"
    assert tags == {1.0: 50, 2.0: 50, 3.0: 50, 4.0: 20, 5.0: 20}, tags
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    (entry,) = [t for t in meta["topics_with_message_count"]
                if t["topic_metadata"]["name"] == "/effort_controller/commands"]
    offered = entry["topic_metadata"]["offered_qos_profiles"]
    assert sorted((p["reliability"], p["depth"]) for p in offered) == [
        ("best_effort", 7), ("reliable", 50)]
    assert check_structure(bag).ok


FOXGLOVE_TS = Path(__file__).resolve().parents[1] / "foxglove_ts"


def test_foxglove_typescript_readers_decode_the_bag(recorded_run) -> None:
    """Foxglove's own readers (@mcap/core indexed reader with its zstd/lz4 handlers,
    @foxglove/rosmsg's ros2msg parser, @foxglove/rosmsg2-serialization's CDR reader;
    versions pinned in tests/foxglove_ts/package-lock.json) read every message."""
    node, npm = shutil.which("node"), shutil.which("npm")
    if not node or not npm:
        pytest.skip("no Node.js here (node and npm are needed for Foxglove's TypeScript readers)")
    if not (FOXGLOVE_TS / "node_modules" / "@mcap" / "core").is_dir():
        setup = subprocess.run([npm, "ci", "--no-audit", "--no-fund"], cwd=FOXGLOVE_TS,
                               capture_output=True, text=True, timeout=600)
        if setup.returncode != 0:
            pytest.skip(f"npm ci failed (no npm registry?): {setup.stderr.strip()[-300:]}")
    path, _ = recorded_run
    proc = subprocess.run([node, "read_bag.js", str(path / "bag_0.mcap")], cwd=FOXGLOVE_TS,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["profile"] == "ros2" and out["publish_before_log"]
    assert out["counts"] == dict.fromkeys(map(resolve, GRAPH_TOPICS), 1001)
    assert out["first"]["/joint_states"]["name"] == ["right_wheel_joint", "left_wheel_joint"]
    assert out["first"]["/odom"]["frame_id"] == "odom"
    with open_bag(path) as bag:
        last = [bag.deserialize(m.data, m.type_name) for m in bag.messages(["/odom"])][-1]
    assert out["last"]["/odom"]["x"] == last.pose.pose.position.x
