"""Truncated, corrupted and killed recordings: every intact chunk recovered, damage named."""

from __future__ import annotations

import os
import random
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

# nh_bag's writer and these tests need mcap (which brings zstandard and lz4) and rosbags:
# pip packages (requirements.lock) that a minimal ROS Python lacks; then this module skips.
pytest.importorskip("mcap")
pytest.importorskip("rosbags")

from bag_samples import TOPICS, make_typestore, sim_messages
from bag_testdata import FLAT_RUN, chunk_layout, write_sample_bag
from nh_bag.check import check_structure
from nh_bag.reader import BagError, open_bag


@pytest.fixture(scope="module")
def layout(sample):
    chunks = chunk_layout(sample.path)
    assert sum(len(c.messages) for c in chunks) == len(sample.sent)
    return chunks


def _write(tmp_path: Path, data: bytes, name: str = "damaged.mcap") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _recovered(path: Path):
    with open_bag(path) as bag:
        return bag, [(m.topic, m.log_time_ns, m.data) for m in bag.messages(log_time_order=False)]


def _sent(sent):
    return [(s.topic, s.log_time_ns, s.data) for s in sent]


def _cuts(layout, size):
    cuts = {20, 100}
    for i in (0, 3, len(layout) // 2, len(layout) - 1):
        c = layout[i]
        cuts |= {c.start, c.start + 40, (c.start + c.end) // 2, c.end, c.end + 10}
    return sorted(x for x in cuts | {size - 500, size - 20, size - 1} if 0 < x < size)


def test_truncation_keeps_exactly_the_complete_chunks(tmp_path, sample, layout):
    good = sample.path.read_bytes()
    sent = _sent(sample.sent)
    for cut in _cuts(layout, len(good)):
        bag, got = _recovered(_write(tmp_path, good[:cut]))
        complete = [c for c in layout if c.end <= cut]
        n = sum(len(c.messages) for c in complete)
        assert got == sent[:n], cut
        first = bag.damage[0]
        assert (first.kind, first.offset) == ("truncated", cut)
        assert f"at byte {cut}" in first.detail
        assert f"recovered {len(complete)} chunks / {n} messages" in first.detail
        if complete:
            assert f"last complete chunk ends at byte {complete[-1].end}" in first.detail
        else:
            assert "no chunk is complete" in first.detail
        if cut < layout[-1].end:
            assert "footer missing" in first.detail
        assert sum(bag.counts().values()) == n
        if cut >= layout[0].start:  # the metadata records precede the first chunk
            assert bag.metadata() == FLAT_RUN


def test_mid_chunk_cut_names_the_partial_chunk(tmp_path, sample, layout):
    chunk = layout[3]
    cut = (chunk.start + chunk.end) // 2
    bag, _ = _recovered(_write(tmp_path, sample.path.read_bytes()[:cut]))
    kinds = [(d.kind, d.offset) for d in bag.damage]
    assert kinds == [("truncated", cut), ("partial_record", chunk.start)]
    assert f"Chunk record at byte {chunk.start}" in bag.damage[1].detail
    assert bag.metadata()["system"] == "car"


def test_cut_sweep_never_raises_and_only_grows(tmp_path, sample):
    good = sample.path.read_bytes()
    sent = _sent(sample.sent)
    previous = -1
    for cut in [*range(0, len(good), len(good) // 60), len(good)]:
        bag, got = _recovered(_write(tmp_path, good[:cut]))
        assert got == sent[: len(got)], cut
        assert len(got) >= previous
        assert bool(bag.damage) is (cut < len(good)), cut
        previous = len(got)
    assert previous == len(sent)


def test_flipped_byte_in_one_chunk_loses_only_that_chunk(tmp_path, sample, layout):
    k = 5
    chunk = layout[k]
    data = bytearray(sample.path.read_bytes())
    data[(chunk.start + chunk.end) // 2] ^= 0x40
    bag, got = _recovered(_write(tmp_path, bytes(data)))
    lost = len(chunk.messages)
    before = sum(len(c.messages) for c in layout[:k])
    sent = _sent(sample.sent)
    assert got == sent[:before] + sent[before + lost :]
    hit = [d for d in bag.damage if d.kind in ("chunk_crc", "chunk")]
    assert [(d.offset, d.lost_messages) for d in hit] == [(chunk.start, lost)]
    assert f"chunk at byte {chunk.start}: " in hit[0].detail
    assert f"skipped {lost} messages" in hit[0].detail
    assert {d.kind for d in bag.damage} >= {"data_crc", "statistics"}


def test_lost_first_chunk_without_summary_reports_orphaned_messages(tmp_path, sample, layout):
    data = bytearray(sample.path.read_bytes()[: layout[9].end])
    first = layout[0]
    data[(first.start + first.end) // 2] ^= 0x40  # the chunk holding every Channel record
    bag, got = _recovered(_write(tmp_path, bytes(data)))
    orphaned = sum(len(c.messages) for c in layout[1:10])
    assert got == []
    lost = [d for d in bag.damage if d.kind == "unknown_channel"]
    assert sum(d.lost_messages for d in lost) == orphaned
    assert len(lost) == len(TOPICS)


@pytest.mark.parametrize("keep_summary", [True, False])
def test_corrupt_record_length_resyncs_at_the_next_chunk(tmp_path, sample, layout, keep_summary):
    k = 7
    chunk = layout[k]
    good = sample.path.read_bytes()
    data = bytearray(good if keep_summary else good[: layout[20].end])
    struct.pack_into("<Q", data, chunk.start + 1, 1 << 40)
    bag, got = _recovered(_write(tmp_path, bytes(data)))
    sent = _sent(sample.sent)
    before = sum(len(c.messages) for c in layout[:k])
    after = sum(len(c.messages) for c in layout[: 21 if not keep_summary else len(layout)])
    assert got == sent[:before] + sent[before + len(chunk.messages) : after]
    framing = [d for d in bag.damage if d.kind == "framing"]
    assert [(d.offset) for d in framing] == [chunk.start]
    assert f"resumed at the chunk at byte {layout[k + 1].start}" in framing[0].detail
    assert bag.summary_ok is keep_summary


def test_not_mcap_and_empty_files(tmp_path):
    with pytest.raises(BagError, match="not an MCAP file"):
        open_bag(_write(tmp_path, b"hello world, not a bag at all"))
    with open_bag(_write(tmp_path, b"", "empty.mcap")) as bag:
        assert [d.kind for d in bag.damage] == ["truncated"] and list(bag) == []


def test_sigkilled_writer_leaves_every_flushed_message(tmp_path):
    path = tmp_path / "killed.mcap"
    flush_every = 0.05
    child = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("killed_writer.py")), str(path),
         str(flush_every)],
        stdout=subprocess.PIPE, text=True,
    )
    flushed = written = 0
    deadline = time.monotonic() + 30
    try:
        for line in child.stdout:
            _, flushed_s, _, written_s = line.split()
            flushed, written = int(flushed_s), int(written_s)
            if flushed >= 1000 and written - flushed >= 50 or time.monotonic() > deadline:
                os.kill(child.pid, signal.SIGKILL)
                break
    finally:
        child.wait(timeout=30)
        rest = child.stdout.read().split()
        child.stdout.close()
    assert child.returncode == -signal.SIGKILL
    print(f"killed after {written} written, {flushed} flushed")
    if rest:
        written = int(rest[-1])
    written += 25  # messages between the last report and the kill
    bag, got = _recovered(path)
    print(f"recovered {len(got)}: {bag.damage_report()}")
    assert flushed <= len(got) <= written
    assert written - len(got) <= 2500 * (flush_every + 0.25)
    store = make_typestore()
    expected = [
        (topic, stamp, bytes(store.serialize_cdr(msg, TOPICS[topic])))
        for topic, stamp, msg in sim_messages(store, duration_s=len(got) / 2500 + 0.01)
    ]
    assert got == expected[: len(got)]
    assert bag.damage[0].kind == "truncated"
    assert bag.metadata() == {"seed": "7", "system": "car"}


def test_random_corruption_never_raises(tmp_path, store):
    """Single-byte flips anywhere, plus cuts: reader and checker report, never crash."""
    path = tmp_path / "small.mcap"
    sent = _sent(write_sample_bag(path, store, seconds=0.5, chunk_size=8 * 1024))
    good = path.read_bytes()
    rng = random.Random(1234)
    for trial in range(80):
        data = bytearray(good)
        for _ in range(rng.choice((1, 1, 3))):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        if trial % 4 == 0:
            data = data[: rng.randrange(len(data))]
        bad = _write(tmp_path, bytes(data))
        try:
            bag, got = _recovered(bad)
        except BagError:
            assert data[:8] != good[:8], trial  # only a destroyed leading magic may refuse
            continue
        assert len(got) <= len(sent)
        assert set(got) <= set(sent), trial  # nothing invented
        if bytes(data) != good:
            assert bag.damage or check_structure(bad).ok is False or got == sent, trial
        report = check_structure(bad)
        assert report.ok is (bytes(data) == good) or report.errors(), trial
