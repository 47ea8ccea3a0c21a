"""check_structure passes our files and names what is wrong in damaged ones."""

from __future__ import annotations

import struct
import subprocess
import sys
import zlib

import pytest

# nh_bag's writer and these tests need mcap (which brings zstandard and lz4) and rosbags:
# pip packages (requirements.lock) that a minimal ROS Python lacks; then this module skips.
pytest.importorskip("mcap")
pytest.importorskip("rosbags")

from bag_testdata import chunk_layout
from nh_bag.check import check_structure

MAGIC = b"\x89MCAP0\r\n"
FOOTER_AND_MAGIC = 9 + 20 + 8


def _footer(data: bytes) -> tuple[int, int]:
    """(footer offset, summary_start) read straight from the bytes."""
    pos = len(data) - FOOTER_AND_MAGIC
    assert data[pos] == 0x02
    return pos, struct.unpack_from("<Q", data, pos + 9)[0]


def _with_summary_crc(data: bytearray) -> bytearray:
    """Recompute the footer's summary CRC after a deliberate summary edit."""
    pos, start = _footer(bytes(data))
    struct.pack_into("<I", data, pos + 9 + 16, zlib.crc32(data[start : pos + 9 + 16]))
    return data


def _summary_record(data: bytes, opcode: int) -> int:
    _, pos = _footer(data)
    while data[pos] != opcode:
        pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
    return pos


@pytest.fixture(scope="module")
def good(sample):
    return sample.path.read_bytes()


def _check(tmp_path, data: bytes, name: str = "bad.mcap"):
    path = tmp_path / name
    path.write_bytes(bytes(data))
    return check_structure(path)


def test_our_file_passes_without_warnings(sample):
    report = check_structure(sample.path)
    assert report.ok, report.format()
    assert report.warnings() == []
    assert report.facts["profile"] == "ros2"
    assert report.facts["messages"] == len(sample.sent)
    assert report.facts["chunks"] == len(chunk_layout(sample.path))
    assert report.facts["compression"] == "zstd"


def test_flipped_byte_in_a_chunk_is_named_with_its_offset(tmp_path, sample, good):
    chunk = chunk_layout(sample.path)[4]
    data = bytearray(good)
    data[(chunk.start + chunk.end) // 2] ^= 0x40
    report = _check(tmp_path, data)
    assert not report.ok
    hits = [f for f in report.errors() if f.kind in ("chunk_crc", "chunk")]
    assert [f.offset for f in hits] == [chunk.start], report.format()
    assert "data_crc" in report.kinds()


def test_truncated_tail_is_reported(tmp_path, good):
    mid_record = _summary_record(good, 0x0B) + 20
    report = _check(tmp_path, good[:mid_record])
    assert {"magic", "footer", "truncated"} <= report.kinds(), report.format()
    assert any(f.kind == "truncated" and f.offset == mid_record - 20 for f in report.errors())
    assert {"magic", "footer"} <= _check(tmp_path, good[:-300], "tail.mcap").kinds()


def test_missing_footer_is_reported(tmp_path, good):
    pos, _ = _footer(good)
    cut = _check(tmp_path, good[:pos], "cut.mcap")
    assert {"magic", "footer"} <= cut.kinds()
    kept_magic = _check(tmp_path, good[:pos] + MAGIC, "nofooter.mcap")
    assert "footer" in kept_magic.kinds() and "magic" not in kept_magic.kinds()


def test_summary_byte_flip_fails_the_summary_crc(tmp_path, good):
    data = bytearray(good)
    data[_summary_record(good, 0x0B) + 12] ^= 0x01  # inside Statistics.message_count
    report = _check(tmp_path, data)
    assert "summary_crc" in report.kinds()
    assert "statistics" in report.kinds()


def test_statistics_that_lie_are_caught_even_with_a_valid_crc(tmp_path, good):
    data = bytearray(good)
    stats = _summary_record(good, 0x0B)
    count = struct.unpack_from("<Q", data, stats + 9)[0]
    struct.pack_into("<Q", data, stats + 9, count + 1)
    report = _check(tmp_path, _with_summary_crc(data))
    assert report.kinds() == {"statistics"}, report.format()
    assert f"message_count = {count + 1}, file has {count}" in report.format()


def test_chunk_index_pointing_nowhere_is_caught(tmp_path, good):
    data = bytearray(good)
    index = _summary_record(good, 0x08)
    offset = struct.unpack_from("<Q", data, index + 9 + 16)[0]
    struct.pack_into("<Q", data, index + 9 + 16, offset + 3)
    report = _check(tmp_path, _with_summary_crc(data))
    assert "chunk_index" in report.kinds(), report.format()


def test_summary_offset_to_a_wrong_group_is_caught(tmp_path, good):
    data = bytearray(good)
    first = _summary_record(good, 0x0E)
    struct.pack_into("<Q", data, first + 9 + 1, struct.unpack_from("<Q", data, first + 10)[0] + 1)
    report = _check(tmp_path, _with_summary_crc(data))
    assert report.kinds() == {"summary_offset"}, report.format()


def test_rosbag2_metadata_inconsistent_with_counts_is_caught(tmp_path, good, sample):
    needle = f"\nmessage_count: {len(sample.sent)}\n".encode()
    at = good.rindex(needle)
    data = bytearray(good)
    data[at : at + len(needle)] = needle.replace(b": 7", b": 6")
    data_end = _footer(good)[1] - 13  # DataEnd (9 + 4 bytes) sits right before the summary
    assert data[data_end] == 0x0F
    struct.pack_into("<I", data, data_end + 9, zlib.crc32(data[:data_end]))
    report = _check(tmp_path, data)
    assert report.kinds() == {"rosbag2_metadata"}, report.format()


def test_cli_exit_codes(tmp_path, sample, good):
    ok = subprocess.run([sys.executable, "-m", "nh_bag.check", str(sample.path)],
                        capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and "result: OK" in ok.stdout
    bad = tmp_path / "tail.mcap"
    bad.write_bytes(good[:-100])
    out = subprocess.run([sys.executable, "-m", "nh_bag.check", str(bad)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "DAMAGED" in out.stdout and "[footer]" in out.stdout
    info = subprocess.run([sys.executable, "-m", "nh_bag.info", str(sample.path)],
                          capture_output=True, text=True, timeout=60)
    assert info.returncode == 0
    assert "Topic: /odom | Type: nav_msgs/msg/Odometry | Count: 1500 | " in info.stdout
    assert "seed: 42" in info.stdout and "Damage:            none" in info.stdout
    damaged = subprocess.run([sys.executable, "-m", "nh_bag.info", str(bad)],
                             capture_output=True, text=True, timeout=60)
    assert damaged.returncode == 1
    assert f"Damage:            file ends at byte {len(good) - 100} without a valid footer" in (
        damaged.stdout
    )


def test_valid_cdr_that_does_not_decode_is_reported(tmp_path, store):
    """Bag poisoning: a JointState whose joint name is not UTF-8 is valid CDR (Cyclone
    passes it, rosbag2 records raw bytes, so does our recorder); the check decodes every
    message with the bag's own schema and names it -- mcap_ros2's decoder raises on it."""
    from bag_samples import JOINTS, TOPICS, nh_msgs_sources
    from nh_bag.writer import BagWriter

    js = store.types["sensor_msgs/msg/JointState"]
    header = store.types["std_msgs/msg/Header"]
    stamp = store.types["builtin_interfaces/msg/Time"]
    empty = __import__("numpy").zeros(3)
    good_js = js(header=header(stamp=stamp(sec=1, nanosec=0), frame_id=""), name=JOINTS,
                 position=empty, velocity=empty, effort=empty)
    data = bytes(store.serialize_cdr(good_js, TOPICS["/joint_states"]))
    poisoned = data.replace(JOINTS[0].encode(), b"\xff\xfe" + JOINTS[0].encode()[2:])
    path = tmp_path / "poisoned.mcap"
    with BagWriter(path) as writer:
        writer.add_topic_from_typestore("/joint_states", TOPICS["/joint_states"], store,
                                        sources=nh_msgs_sources())
        for k in range(10):
            writer.write("/joint_states", poisoned if k in (3, 7) else data, 10**9 * (k + 1))
    report = check_structure(path)
    assert not report.ok
    hits = [f for f in report.errors() if f.kind == "undecodable"]
    assert len(hits) == 1 and "2 of 10 messages on /joint_states" in hits[0].message, (
        report.format())
    assert "'utf-8' codec can't decode" in hits[0].message
    assert report.facts["decoded"] == 8 and report.facts["undecodable"] == 2
    # The claim, with the reader that crashed on such a bag:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f, pytest.raises(UnicodeDecodeError):
        for _ in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            pass
