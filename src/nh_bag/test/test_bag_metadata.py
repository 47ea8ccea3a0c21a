"""nh_run and rosbag2 metadata records, QoS strings and the yaml-cpp style emitter."""

from __future__ import annotations

import pytest
import yaml

# nh_bag's writer and these tests need mcap (which brings zstandard and lz4) and rosbags:
# pip packages (requirements.lock) that a minimal ROS Python lacks; then this module skips.
pytest.importorskip("mcap")
pytest.importorskip("rosbags")

from bag_samples import TOPICS
from bag_testdata import FLAT_RUN, RUN
from mcap.reader import make_reader
from nh_bag.bag_metadata import flatten_run_metadata
from nh_bag.qos import (
    QosProfile,
    offered_qos_profiles_yaml,
    parse_offered_qos_profiles,
    qos_profiles_yaml,
)
from nh_bag.reader import open_bag
from nh_bag.writer import BagWriter
from nh_bag.yaml_block import dump, scalar


def _records(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        return [(m.name, m.metadata) for m in reader.iter_metadata()]


def test_flatten_run_parameters():
    assert flatten_run_metadata(RUN) == FLAT_RUN
    assert flatten_run_metadata({"a": {"b": {"c": True}}, "e": {}}) == {"a.b.c": "true", "e": "{}"}


def test_nh_run_and_rosbag2_records_as_any_mcap_tool_sees_them(sample):
    records = _records(sample.path)
    assert [name for name, _ in records] == ["rosbag2", "nh_run", "rosbag2"]
    assert records[1][1] == FLAT_RUN
    first, last = records[0][1]["serialized_metadata"], records[2][1]["serialized_metadata"]
    assert yaml.safe_load(first)["message_count"] == 0
    node = yaml.safe_load(last)
    assert "rosbag2_bagfile_information" not in node  # the plugin stores the bare node
    assert list(node) == [
        "version", "storage_identifier", "duration", "starting_time", "message_count",
        "topics_with_message_count", "compression_format", "compression_mode",
        "relative_file_paths", "files", "custom_data", "ros_distro",
    ]
    assert node["version"] == 9 and node["storage_identifier"] == "mcap"
    assert node["ros_distro"] == "jazzy"
    assert node["custom_data"] == FLAT_RUN
    assert node["message_count"] == len(sample.sent) == node["files"][0]["message_count"]
    times = [s.log_time_ns for s in sample.sent]
    assert node["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert node["duration"]["nanoseconds"] == max(times) - min(times)
    assert node["relative_file_paths"] == ["sample.mcap"]
    topics = {t["topic_metadata"]["name"]: t for t in node["topics_with_message_count"]}
    assert {k: v["message_count"] for k, v in topics.items()} == {t: 1500 for t in TOPICS}
    odom = topics["/odom"]["topic_metadata"]
    assert odom["type"] == "nav_msgs/msg/Odometry" and odom["serialization_format"] == "cdr"
    assert odom["offered_qos_profiles"][0]["reliability"] == "reliable"
    assert odom["type_description_hash"].startswith("RIHS01_")
    assert not last.endswith("\n") and "\n  - topic_metadata:\n      name: " in last


def test_channel_qos_string_is_a_yaml_list_and_hash_matches_typestore(sample, store):
    with open_bag(sample.path) as bag:
        topics = bag.topics()
        assert bag.metadata() == FLAT_RUN
        assert bag.rosbag2_metadata()["message_count"] == len(sample.sent)
    for name, info in topics.items():
        profiles = yaml.safe_load(info.offered_qos_profiles)
        assert isinstance(profiles, list) and profiles[0]["history"] == "keep_last", name
        assert info.type_hash == store.hash_rihs01(TOPICS[name])
    assert topics["/joint_states"].type_hash == (
        "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
    )


def test_qos_helper_versions():
    v9 = qos_profiles_yaml("best_effort", "transient_local", "keep_last", 1)
    assert v9.splitlines()[:4] == [
        "- history: keep_last", "  depth: 1", "  reliability: best_effort",
        "  durability: transient_local",
    ]
    assert "  deadline:\n    sec: 9223372036\n    nsec: 854775807" in v9
    v8 = parse_offered_qos_profiles(qos_profiles_yaml("best_effort", "volatile", version=8))
    assert (v8[0]["history"], v8[0]["reliability"], v8[0]["durability"]) == (1, 2, 2)
    assert v8[0]["liveliness"] == 1
    two = offered_qos_profiles_yaml([QosProfile(), QosProfile(depth=5)])
    assert [p["depth"] for p in parse_offered_qos_profiles(two)] == [10, 5]
    assert offered_qos_profiles_yaml([]) == "[]"
    with pytest.raises(ValueError, match="reliability"):
        qos_profiles_yaml("sometimes")
    with pytest.raises(ValueError, match="list"):
        parse_offered_qos_profiles("history: keep_last")


def test_empty_bag_metadata_like_rosbag2(tmp_path):
    path = tmp_path / "empty.mcap"
    BagWriter(path).close()
    with open_bag(path) as bag:
        assert bag.ok and bag.message_count == 0
        node = bag.rosbag2_metadata()
    text = _records(path)[-1][1]["serialized_metadata"]
    assert "\ncustom_data: ~\n" in text and "topics_with_message_count:\n  []\n" in text
    assert node["starting_time"]["nanoseconds_since_epoch"] == 2**63 - 1


@pytest.mark.parametrize(
    "value",
    ["", "true", "1.5", "~", "null", "a: b", "#x", " lead", "trail ", "[1, 2]", "0x10",
     "2001-01-01", "multi\nline", 'quote"d', "ünïcode", "/odom", "RIHS01_ab", "yes"],
)
def test_yaml_scalars_read_back_as_the_same_string(value):
    assert yaml.safe_load(dump({"k": value})) == {"k": value}


def test_yaml_layout_matches_yaml_cpp():
    text = dump({"a": [], "b": {"c": 1, "d": [{"e": "f", "g": [1]}]}, "h": None, "i": ""})
    assert text == 'a:\n  []\nb:\n  c: 1\n  d:\n    - e: f\n      g:\n        - 1\nh: ~\ni: ""'
    assert scalar(False) == "false" and scalar("plain_name") == "plain_name"
