"""A recorded bag reads back identically through rosbags, mcap + mcap_ros2 and our reader."""

from __future__ import annotations

import warnings

import pytest

# nh_bag's writer and these tests need mcap (which brings zstandard and lz4) and rosbags:
# pip packages (requirements.lock) that a minimal ROS Python lacks; then this module skips.
pytest.importorskip("mcap")
pytest.importorskip("rosbags")

from bag_samples import TOPICS, sim_messages
from bag_testdata import PUBLISH_LAG_NS, per_topic, plain
from mcap.reader import make_reader
from nh_bag.check import check_structure
from nh_bag.reader import open_bag
from nh_bag.writer import BagWriter
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore

with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages


def test_sample_covers_every_topic_at_500_hz(sample):
    by_topic = per_topic(sample.sent)
    assert set(by_topic) == set(TOPICS)
    assert {len(v) for v in by_topic.values()} == {1500}
    times = [s.log_time_ns for s in by_topic["/odom"]]
    assert {b - a for a, b in zip(times, times[1:], strict=False)} == {2_000_000}


def test_rosbags_reads_the_bare_mcap_file(sample, store):
    expected = per_topic(sample.sent)
    with RosbagsReader(sample.path) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: c.msgtype for t, c in conns.items()} == TOPICS
        assert {t: c.msgcount for t, c in conns.items()} == {t: 1500 for t in TOPICS}
        assert reader.message_count == len(sample.sent)
        got = per_topic(
            (c.topic, t, bytes(raw)) for c, t, raw in reader.messages()
        )
        qos = conns["/odom"].ext.offered_qos_profiles
    assert qos and qos[0].depth == 10 and qos[0].reliability.name == "RELIABLE"
    for topic, items in expected.items():
        assert [(t, d) for _, t, d in got[topic]] == [(s.log_time_ns, s.data) for s in items]
        last = store.deserialize_cdr(got[topic][-1][2], TOPICS[topic])
        assert plain(last) == plain(items[-1].msg)


def test_mcap_ros2_decodes_every_message_from_our_schemas(sample):
    expected = per_topic(sample.sent)
    got = per_topic(
        (m.channel.topic, m.log_time_ns, m.publish_time_ns, m.schema.name, plain(m.ros_msg))
        for m in read_ros2_messages(str(sample.path))
    )
    assert set(got) == set(expected)
    for topic, items in expected.items():
        assert [g[1] for g in got[topic]] == [s.log_time_ns for s in items]
        assert [g[2] for g in got[topic]] == [s.log_time_ns - PUBLISH_LAG_NS for s in items]
        assert {g[3] for g in got[topic]} == {TOPICS[topic]}
        assert [g[4] for g in got[topic]] == [plain(s.msg) for s in items], topic


def test_mcap_library_sees_ros2_profile_chunks_and_per_channel_sequences(sample):
    with open(sample.path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        header = reader.get_header()
        summary = reader.get_summary()
        seqs: dict[str, list[int]] = {}
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            seqs.setdefault(channel.topic, []).append(message.sequence)
    assert header.profile == "ros2"
    assert summary.statistics.message_count == len(sample.sent)
    assert len(summary.chunk_indexes) >= 10
    assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    for channel in summary.channels.values():
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
    assert {t: s == list(range(1, 1501)) for t, s in seqs.items()} == {t: True for t in TOPICS}


def test_our_reader_matches_what_was_sent(sample):
    with open_bag(sample.path) as bag:
        assert bag.ok, bag.damage_report()
        assert bag.summary_ok
        assert bag.counts() == {t: 1500 for t in TOPICS}
        assert {t: i.type_name for t, i in bag.topics().items()} == TOPICS
        got = list(bag)
        decoded = per_topic(bag.decoded())
    assert len(got) == len(sample.sent)
    assert [m.log_time_ns for m in got] == sorted(m.log_time_ns for m in got)
    expected = per_topic(sample.sent)
    mine = per_topic(got)
    for topic, items in expected.items():
        assert [(m.type_name, m.log_time_ns, m.data) for m in mine[topic]] == [
            (s.type_name, s.log_time_ns, s.data) for s in items
        ]
        assert [plain(d[3]) for d in decoded[topic]] == [plain(s.msg) for s in items]


def test_our_reader_is_self_describing_for_custom_types(sample):
    """Without a caller typestore, nh_msgs types come from the bag's own schema text."""
    plain_jazzy = get_typestore(Stores.ROS2_JAZZY)
    assert "nh_msgs/msg/ReducedVelocityStamped" not in plain_jazzy.fielddefs
    with open_bag(sample.path, typestore=plain_jazzy) as bag:
        last = list(bag.decoded(["/stabilizer/reduced_velocity"]))[-1][3]
        assert bag.schema_problems == {}
    sent = [s for s in sample.sent if s.topic == "/stabilizer/reduced_velocity"][-1]
    assert plain(last) == plain(sent.msg)
    assert type(last).STATUS_INVALID_STATE == 2


def test_file_order_iteration_and_topic_filter(sample):
    with open_bag(sample.path) as bag:
        in_file_order = [(m.topic, m.log_time_ns) for m in bag.messages(log_time_order=False)]
        clock = list(bag.messages(["/clock"]))
    assert in_file_order == [(s.topic, s.log_time_ns) for s in sample.sent]
    assert [m.topic for m in clock] == ["/clock"] * 1500


def test_writer_rejects_bad_input(tmp_path, store):
    with BagWriter(tmp_path / "x.mcap") as writer:
        writer.add_topic_from_typestore("/clock", "rosgraph_msgs/msg/Clock", store)
        with pytest.raises(ValueError, match="not yet added"):
            writer.add_topic_from_typestore("/clock", "rosgraph_msgs/msg/Clock", store)
        with pytest.raises(ValueError, match="pkg/msg/Type"):
            writer.add_topic("/a", "rosgraph_msgs/Clock", "")
        with pytest.raises(ValueError, match="RIHS01"):
            writer.add_topic("/a", "rosgraph_msgs/msg/Clock", "", type_hash="md5")
        with pytest.raises(ValueError, match="CDR"):
            writer.write("/clock", b"\x12\x34", 1)
        with pytest.raises(KeyError):
            writer.write("/nope", b"\x00\x01\x00\x00", 1)
        assert writer.message_counts() == {"/clock": 0}
    with pytest.raises(ValueError, match="closed"):
        writer.flush()


@pytest.mark.parametrize("compression", ["lz4", "none"])
def test_other_chunk_compressions_roundtrip(tmp_path, store, compression):
    path = tmp_path / f"{compression}.mcap"
    sent = []
    with BagWriter(path, compression=compression, chunk_size=16 * 1024) as writer:
        for topic, type_name in TOPICS.items():
            writer.add_topic_from_typestore(topic, type_name, store)
        for topic, stamp, msg in sim_messages(store, duration_s=0.4):
            data = store.serialize_cdr(msg, TOPICS[topic])
            writer.write(topic, data, stamp)
            sent.append((topic, stamp, bytes(data)))
    report = check_structure(path)
    assert report.ok and report.facts["compression"] == compression, report.format()
    with open_bag(path) as bag:
        got = [(m.topic, m.log_time_ns, m.data) for m in bag.messages(log_time_order=False)]
    assert got == sent
    with RosbagsReader(path) as reader:
        assert reader.message_count == len(sent)
