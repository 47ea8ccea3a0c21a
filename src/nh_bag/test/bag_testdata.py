"""Shared test data for the bag tests: a recorded sample bag and its layout per the mcap library."""

from __future__ import annotations

import dataclasses
import io
from pathlib import Path
from typing import NamedTuple

import numpy as np
from bag_samples import TOPICS, nh_msgs_sources, sim_messages
from mcap.records import Chunk, ChunkIndex, Message
from mcap.stream_reader import StreamReader, breakup_chunk
from nh_bag.writer import BagWriter

RUN = {
    "system": "car",
    "gains": {"k_rho": 1.5, "k_theta": [2.0, 0.5]},
    "initial_condition": [1.5, -0.8, 0.6],
    "seed": 42,
    "software_version": "nh_bringup 0.1.0",
}
FLAT_RUN = {
    "system": "car",
    "gains.k_rho": "1.5",
    "gains.k_theta": "[2.0, 0.5]",
    "initial_condition": "[1.5, -0.8, 0.6]",
    "seed": "42",
    "software_version": "nh_bringup 0.1.0",
}
PUBLISH_LAG_NS = 150_000  # publish time = log time - 150 us


class Sent(NamedTuple):
    topic: str
    type_name: str
    log_time_ns: int
    data: bytes
    msg: object


def write_sample_bag(
    path: Path, store: object, *, seconds: float = 3.0, chunk_size: int = 64 * 1024
) -> list[Sent]:
    """Record the 5-topic sample traffic; returns what was sent, in write order."""
    sent: list[Sent] = []
    with BagWriter(path, metadata=RUN, chunk_size=chunk_size) as writer:
        for topic, type_name in TOPICS.items():
            writer.add_topic_from_typestore(topic, type_name, store, sources=nh_msgs_sources())
        traffic = sim_messages(store, duration_s=seconds, t0_ns=1_700_000_000 * 10**9)
        for topic, stamp, msg in traffic:
            data = store.serialize_cdr(msg, TOPICS[topic])
            writer.write(topic, data, stamp + PUBLISH_LAG_NS, stamp)
            sent.append(Sent(topic, TOPICS[topic], stamp + PUBLISH_LAG_NS, bytes(data), msg))
    return sent


def plain(obj: object) -> object:
    """A message (rosbags dataclass or mcap_ros2 dynamic object) as nested plain values."""
    if isinstance(obj, np.ndarray):
        return [plain(x) for x in obj.tolist()]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, list | tuple):
        return [plain(x) for x in obj]
    if dataclasses.is_dataclass(obj):
        # rosbags classes also carry __msgtype__ and the constants (UPPER_CASE) as fields.
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if f.name != "__msgtype__" and not f.name.isupper()}
    slots = getattr(type(obj), "__slots__", None)
    if slots:
        return {name: plain(getattr(obj, name)) for name in slots}
    return obj


def per_topic(items) -> dict[str, list]:
    """Group (topic, ...) tuples by topic, keeping order."""
    out: dict[str, list] = {}
    for item in items:
        out.setdefault(item[0], []).append(item)
    return out


class ChunkLayout(NamedTuple):
    start: int  # record offset
    end: int  # offset just past the chunk record
    messages: list[tuple[int, int]]  # (channel id, log time), in record order


def chunk_layout(path: Path) -> list[ChunkLayout]:
    """Chunks of a file as the mcap library sees them (offsets from its own stream reader)."""
    data = path.read_bytes()
    reader = StreamReader(io.BytesIO(data), emit_chunks=True)
    starts = []
    summary_chunks = {}
    records = list(reader.records)
    for rec in records:
        if isinstance(rec, ChunkIndex):
            summary_chunks[rec.chunk_start_offset] = rec.chunk_length
    starts = sorted(summary_chunks)
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert len(chunks) == len(starts)
    out = []
    for start, chunk in zip(starts, chunks, strict=True):
        msgs = [(r.channel_id, r.log_time) for r in breakup_chunk(chunk, validate_crc=True)
                if isinstance(r, Message)]
        out.append(ChunkLayout(start, start + summary_chunks[start], msgs))
    return out
