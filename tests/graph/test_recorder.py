"""A recorded graph run is a rosbag2 MCAP file that independent readers agree on.

One short lockstep run with the recorder; then the file is checked
structurally (magic, CRCs, summary, indexes, statistics) and read back
message for message by rosbags' rosbag2 reader and by mcap + mcap-ros2-support,
and both must equal what the nodes say they published (nothing dropped).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from dds_domains import claim_domain
from mcap_ros2.reader import read_ros2_messages
from nh_bringup.bag.check import check_structure
from nh_bringup.bag.message_definition import types_from_schema
from nh_bringup.bag.reader import open_bag
from nh_bringup.graph import CONFIG_DIR, GraphRun, run_graph
from nh_bringup.recorder_node import GRAPH_TOPICS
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
    return run_dir / "run.mcap", summary


def test_nothing_published_is_lost(recorded_run) -> None:
    _, summary = recorded_run
    rec = summary["recording"]
    assert rec["dropped"] == 0, rec
    for topic in GRAPH_TOPICS:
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
    by_mcap = [(m.channel.topic, m.log_time_ns, m.ros_msg) for m in read_ros2_messages(str(path))]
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
