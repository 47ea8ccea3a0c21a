"""Open one ``.mcap`` bag, intact or damaged, and say exactly what is wrong with it.

``open_bag`` walks the data section record by record (for a sequential read this costs
the same as following the chunk index, and the same code copes with damage).  A valid
footer + summary (summary CRC checked) supplies channel definitions and statistics to
cross-check; without one, everything comes from the walk.  Every chunk is decompressed
and CRC-checked at open, so ``counts()`` are the messages that will actually be read.
Damage never raises: each problem becomes a ``BagDamage`` (kind, byte offset, sentence)
and every intact chunk is kept.  Only a file that is not MCAP at all raises ``BagError``.

Size: one module because it is one class: ``Bag`` walks the data section once at open
(keeping every intact chunk, recording each damage, resynchronising after it) and its
accessors (``topics``, ``counts``, ``messages``, ``typestore``) read the state that walk
built; the record layouts it parses are already apart in ``mcap_records``.
"""

from __future__ import annotations

import heapq
import mmap
import os
import zlib
from collections import Counter
from collections.abc import Iterable, Iterator
from contextlib import suppress
from dataclasses import dataclass, field, replace
from typing import NamedTuple

from . import mcap_records as mr
from .bag_metadata import RECORD_KEY, RECORD_NAME, RUN_RECORD_NAME, parse_bag_metadata
from .layout import resolve_mcap
from .message_definition import normalize, register_schema_types

_MAX_CHUNK = 1 << 31  # sanity bound on a declared uncompressed chunk size while resyncing
_MAX_CDR_KIND = 0x0B  # highest RTPS encapsulation kind (CDR2/XCDR2 variants)
_SUMMARY_ONLY = frozenset(
    {mr.Op.CHUNK_INDEX, mr.Op.ATTACHMENT_INDEX, mr.Op.METADATA_INDEX, mr.Op.STATISTICS,
     mr.Op.SUMMARY_OFFSET}
)


class BagError(Exception):
    """The file is not an MCAP file (or cannot be read at all)."""


@dataclass(frozen=True)
class BagDamage:
    """One problem found in a bag: what, where (byte offset) and a full sentence."""

    kind: str
    offset: int
    detail: str
    lost_messages: int | None = None

    def __str__(self) -> str:
        return self.detail


@dataclass(frozen=True)
class TopicInfo:
    """A topic as recorded: type, count actually recovered, QoS string and type hash."""

    name: str
    type_name: str
    message_count: int
    offered_qos_profiles: str
    type_hash: str
    message_encoding: str
    schema_encoding: str


class BagMessage(NamedTuple):
    """One recorded message; ``data`` is the CDR payload with its 4-byte header."""

    topic: str
    type_name: str
    log_time_ns: int
    data: bytes


@dataclass
class _Group:
    """A verified chunk, or a run of loose (unchunked) messages, in file order."""

    offset: int
    end: int
    chunk: mr.Chunk | None
    inner_limit: int = 0  # chunk: stop parsing the records at this offset
    loose: list[int] = field(default_factory=list)
    count: int = 0
    start_time: int = 2**64
    end_time: int = 0

    def take_time(self, t: int) -> None:
        self.count += 1
        self.start_time = min(self.start_time, t)
        self.end_time = max(self.end_time, t)


class Bag:
    """A bag opened by ``open_bag``; iterate it for ``(topic, type, log_time_ns, cdr)``."""

    def __init__(self, path: str | os.PathLike[str], typestore: object | None = None) -> None:
        try:
            self.path = resolve_mcap(path)  # a file, a bag directory or a run directory
        except FileNotFoundError as exc:
            raise BagError(str(exc)) from None
        self.damage: list[BagDamage] = []
        self.header: mr.Header | None = None
        self.schemas: dict[int, mr.Schema] = {}
        self.channels: dict[int, mr.Channel] = {}
        self.statistics: mr.Statistics | None = None
        self.summary_ok = False
        self.data_end_offset: int | None = None
        self.schema_problems: dict[str, str] = {}
        self._groups: list[_Group] = []
        self._channel_counts: Counter[int] = Counter()
        self._metadata: dict[str, list[dict[str, str]]] = {}
        self._rosbag2: dict[str, object] | None = None
        self._chunk_index_offsets: list[int] = []
        self._typestore = typestore
        self._types_ready = False
        try:
            with open(self.path, "rb") as fh:
                self.size = os.fstat(fh.fileno()).st_size
                self._buf: mmap.mmap | bytes = (
                    mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) if self.size else b""
                )
        except OSError as exc:
            raise BagError(f"{self.path}: cannot read: {exc}") from exc
        try:
            self._scan()
        except BaseException:
            self.close()
            raise
        self.namespace = ""

    def strip_topic_prefix(self, prefix: str) -> None:
        """Read the topics under ``prefix`` without it (``/robot1/odom`` as ``/odom``):
        a namespaced robot's bag under the graph's own names; ``namespace`` says which
        prefix was stripped. The caller decides the prefix (the bag knows no graph)."""
        from dataclasses import replace as dc_replace

        prefix = "/" + prefix.strip("/") if prefix.strip("/") else ""
        if not prefix:
            return
        self.namespace = prefix
        self.channels = {
            cid: dc_replace(ch, topic=ch.topic[len(prefix):])
            if ch.topic.startswith(prefix + "/") else ch
            for cid, ch in self.channels.items()}

    # ------------------------------------------------------------------ open-time walk
    def _hurt(self, kind: str, offset: int, detail: str, lost: int | None = None) -> None:
        self.damage.append(BagDamage(kind, offset, detail, lost))

    def _scan(self) -> None:
        buf, size = self._buf, self.size
        if size < len(mr.MAGIC) or buf[: len(mr.MAGIC)] != mr.MAGIC:
            if size < len(mr.MAGIC) and mr.MAGIC.startswith(bytes(buf[:size])):
                self._hurt("truncated", size, f"file truncated at byte {size}: "
                           "not even the 8-byte MCAP magic is complete; recovered nothing")
                return
            raise BagError(f"{self.path}: not an MCAP file (leading magic missing)")
        found = mr.read_footer(buf)
        limit = size
        if found is not None:
            footer_pos, footer = found
            limit = footer_pos
            if self._read_summary(footer_pos, footer) and footer.summary_start:
                limit = footer.summary_start
        self._walk(len(mr.MAGIC), limit)
        self._settle(found is not None)

    def _read_summary(self, footer_pos: int, footer: mr.Footer) -> bool:
        start = footer.summary_start
        if start == 0:
            return True
        if not len(mr.MAGIC) <= start <= footer_pos:
            self._hurt("footer", footer_pos, f"footer at byte {footer_pos}: summary_start {start}"
                       " lies outside the file; summary ignored")
            return False
        crc = footer.summary_crc
        if crc and mr.summary_crc(self._buf, footer_pos, footer) != crc:
            self._hurt("summary_crc", start, f"summary at byte {start}: CRC mismatch; summary "
                       "ignored, contents recovered by linear scan")
            return False
        schemas, channels, chunk_offsets, stats = {}, {}, [], None
        try:
            for rec in mr.iter_records(self._buf, start, footer_pos):
                if rec.opcode == mr.Op.SCHEMA:
                    s = mr.parse(rec)
                    schemas[s.id] = s
                elif rec.opcode == mr.Op.CHANNEL:
                    c = mr.parse(rec)
                    channels[c.id] = c
                elif rec.opcode == mr.Op.CHUNK_INDEX:
                    chunk_offsets.append(mr.parse(rec).chunk_start_offset)
                elif rec.opcode == mr.Op.STATISTICS:
                    stats = mr.parse(rec)
        except mr.RecordError as exc:
            self._hurt("summary", start, f"summary at byte {start}: {exc}; summary ignored")
            return False
        self.schemas.update(schemas)
        self.channels.update(channels)
        self.statistics = stats
        self._chunk_index_offsets = sorted(chunk_offsets)
        self.summary_ok = True
        return True

    def _walk(self, pos: int, limit: int) -> None:
        """The data section's records (the shared RecordStream frames them); where the
        framing breaks, resume at the next chunk that decompresses with a good CRC."""
        loose: _Group | None = None
        stream = mr.RecordStream(self._buf, pos, limit)
        for event in stream:
            if isinstance(event, mr.Unframed):
                at = event.offset
                nxt = self._resync(at + 1, limit)
                if event.kind == "truncated":
                    if nxt is None:
                        ends = "file" if limit == self.size else "data section"
                        self._hurt("partial_record", at, f"{event.error} (the {ends} ends at "
                                   f"byte {limit}); dropped")
                        return
                    self._hurt("framing", at, f"record at byte {at} has a corrupt length; "
                               f"bytes {at}..{nxt} skipped, resumed at the chunk at byte {nxt}")
                else:
                    end = limit if nxt is None else nxt
                    self._hurt("framing", at, f"invalid opcode 0x{event.opcode:02x} at byte "
                               f"{at}; bytes {at}..{end} skipped" + (
                                   "" if nxt is None else f", resumed at the chunk at byte {nxt}"))
                    if nxt is None:
                        return
                stream.resume(nxt)
                loose = None
                continue
            rec, section = event
            op, at = rec.opcode, rec.offset
            if section == "start":
                if op == mr.Op.HEADER:
                    self._take_header(rec)
                    continue
                self._hurt("header", at, f"first record at byte {at} is {mr.op_name(op)}, "
                           "not Header")
            if op == mr.Op.HEADER:
                self._hurt("header", at, f"second Header record at byte {at}; ignored")
            elif op == mr.Op.CHUNK:
                loose = None
                self._take_chunk(rec)
            elif op == mr.Op.MESSAGE:
                if loose is None:
                    loose = _Group(at, rec.end, None)
                    self._groups.append(loose)
                self._take_loose(rec, loose)
            elif op in (mr.Op.SCHEMA, mr.Op.CHANNEL):
                self._take_definition(rec, at)
            elif op == mr.Op.METADATA:
                self._take_metadata(rec)
            elif op in (mr.Op.DATA_END, mr.Op.FOOTER):
                if op == mr.Op.DATA_END:
                    self._take_data_end(rec)
                return
            elif op in _SUMMARY_ONLY:
                self._hurt("placement", at, f"{mr.op_name(op)} record at byte {at} inside "
                           "the data section (a damaged record?); ignored")

    def _take_header(self, rec: mr.RawRecord) -> None:
        try:
            self.header = mr.parse(rec)
        except mr.RecordError as exc:
            self._hurt("header", rec.offset, f"Header at byte {rec.offset}: {exc}")
            return
        if self.header.profile != "ros2":
            self._hurt("profile", rec.offset, f"Header profile is {self.header.profile!r}, "
                       "not 'ros2'")

    def _take_definition(self, rec: mr.RawRecord, where: int) -> None:
        try:
            item = mr.parse(rec)
        except mr.RecordError as exc:
            self._hurt("definition", where, f"{mr.op_name(rec.opcode)} at byte {where}: {exc}")
            return
        table = self.schemas if rec.opcode == mr.Op.SCHEMA else self.channels
        table.setdefault(item.id, item)

    def _take_metadata(self, rec: mr.RawRecord) -> None:
        try:
            meta = mr.parse(rec)
        except mr.RecordError as exc:
            self._hurt("metadata", rec.offset, f"Metadata at byte {rec.offset}: {exc}; ignored")
            return
        self._metadata.setdefault(meta.name, []).append(meta.metadata)

    def _take_data_end(self, rec: mr.RawRecord) -> None:
        self.data_end_offset = rec.offset
        try:
            crc = mr.parse(rec).data_section_crc
        except mr.RecordError as exc:
            self._hurt("data_end", rec.offset, f"DataEnd at byte {rec.offset}: {exc}")
            return
        if crc and zlib.crc32(self._buf[: rec.offset]) != crc:
            self._hurt("data_crc", rec.offset, f"data section (bytes 0..{rec.offset}): CRC "
                       "mismatch, some bytes were altered")

    def _take_loose(self, rec: mr.RawRecord, group: _Group) -> None:
        try:
            head, payload = mr.message_payload(rec)
        except mr.RecordError as exc:
            self._hurt("message", rec.offset, f"Message at byte {rec.offset}: {exc}; skipped", 1)
            return
        if len(payload) < 4 or payload[0] != 0 or payload[1] > _MAX_CDR_KIND:
            # No CRC covers loose records: a payload that is not CDR means a damaged record
            # (e.g. another record whose opcode byte was hit).
            self._hurt("message", rec.offset, f"Message at byte {rec.offset} has no CDR "
                       "header (a damaged record?); skipped", 1)
            return
        group.loose.append(rec.offset)
        group.end = rec.end
        group.take_time(head.log_time)
        self._channel_counts[head.channel_id] += 1

    def _indexed_count(self, pos: int) -> int | None:
        """Messages listed by the MessageIndex records that follow a chunk ending at pos."""
        total, seen = 0, False
        try:
            while pos < self.size and self._buf[pos] == mr.Op.MESSAGE_INDEX:
                rec = mr.read_record(self._buf, pos, self.size)
                total += len(mr.parse(rec).entries)
                seen, pos = True, rec.end
        except mr.RecordError:
            pass
        return total if seen else None

    def _chunk_bad(self, rec: mr.RawRecord, kind: str, why: str) -> None:
        lost = self._indexed_count(rec.end)
        what = "an unknown number of" if lost is None else str(lost)
        self._hurt(kind, rec.offset, f"chunk at byte {rec.offset}: {why}, skipped {what} "
                   "messages", lost)

    def _open_chunk(self, rec: mr.RawRecord) -> tuple[mr.Chunk, bytes] | tuple[None, str]:
        try:
            chunk = mr.parse(rec)
        except mr.RecordError as exc:
            return None, f"unreadable chunk header ({exc})"
        body = rec.content[chunk.records_offset : chunk.records_offset + chunk.records_length]
        try:
            data = mr.decompress(chunk.compression, body, chunk.uncompressed_size)
        except mr.DecompressError as exc:
            return None, str(exc)
        if len(data) != chunk.uncompressed_size:
            return None, (f"decompressed to {len(data)} bytes, header says "
                          f"{chunk.uncompressed_size}")
        if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
            return None, "CRC mismatch"
        return chunk, data

    def _take_chunk(self, rec: mr.RawRecord) -> None:
        chunk, data = self._open_chunk(rec)
        if chunk is None:
            kind = "chunk_crc" if data == "CRC mismatch" else "chunk"
            self._chunk_bad(rec, kind, str(data))
            return
        group = _Group(rec.offset, rec.end, chunk, inner_limit=len(data))
        pos = 0
        try:
            for inner in mr.iter_records(data, 0, len(data)):
                pos = inner.offset
                if inner.opcode == mr.Op.MESSAGE:
                    head, _ = mr.message_payload(inner)
                    group.take_time(head.log_time)
                    self._channel_counts[head.channel_id] += 1
                elif inner.opcode in (mr.Op.SCHEMA, mr.Op.CHANNEL):
                    self._take_definition(inner, rec.offset)
        except mr.RecordError as exc:
            group.inner_limit = pos
            self._hurt("chunk_records", rec.offset, f"chunk at byte {rec.offset}: records "
                       f"break at chunk offset {pos} ({exc}); kept the {group.count} messages "
                       "before it")
        self._groups.append(group)

    def _resync(self, pos: int, limit: int) -> int | None:
        """Offset of the next chunk at or after pos that decompresses with a good CRC."""
        candidates = [o for o in self._chunk_index_offsets if pos <= o < limit]
        for offset in candidates:
            if self._good_chunk_at(offset, limit):
                return offset
        buf = self._buf
        find = buf.find
        p = find(bytes([mr.Op.CHUNK]), pos, limit)
        while p != -1:
            if self._good_chunk_at(p, limit):
                return p
            p = find(bytes([mr.Op.CHUNK]), p + 1, limit)
        return None

    def _good_chunk_at(self, offset: int, limit: int) -> bool:
        try:
            rec = mr.read_record(self._buf, offset, limit)
            head = mr.parse(rec)
        except mr.RecordError:
            return False
        if head.compression not in mr.COMPRESSIONS or head.uncompressed_size > _MAX_CHUNK:
            return False
        if head.uncompressed_crc == 0 or head.message_start_time > head.message_end_time:
            return False
        chunk, _ = self._open_chunk(rec)
        return chunk is not None

    def _settle(self, footer_found: bool) -> None:
        chunks = [g for g in self._groups if g.chunk is not None]
        total = sum(g.count for g in self._groups)
        if not footer_found:
            last = max((g.end for g in chunks), default=None)
            where = "no chunk is complete" if last is None else (
                f"last complete chunk ends at byte {last}")
            if self.data_end_offset is not None:
                head = (f"file ends at byte {self.size} without a valid footer and trailing "
                        "magic (data section complete)")
            else:
                head = f"file truncated at byte {self.size}: footer missing"
            self.damage.insert(0, BagDamage("truncated", self.size, f"{head}; recovered "
                                            f"{len(chunks)} chunks / {total} messages, {where}"))
        for cid, n in sorted(self._channel_counts.items()):
            if cid not in self.channels:
                self._hurt("unknown_channel", 0, f"{n} messages on channel {cid}, whose Channel "
                           "record was lost; skipped", n)
        if self.statistics is not None and self.statistics.message_count != total:
            self._hurt("statistics", 0, f"summary statistics list "
                       f"{self.statistics.message_count} messages, {total} were recovered")
        runs = self._metadata.get(RECORD_NAME, [])
        if runs and RECORD_KEY in runs[-1]:
            try:
                self._rosbag2 = parse_bag_metadata(runs[-1][RECORD_KEY])
            except ValueError as exc:
                self._hurt("rosbag2_metadata", 0, f"rosbag2 metadata record: {exc}")

    # ------------------------------------------------------------------ queries
    @property
    def ok(self) -> bool:
        """True when no damage was found."""
        return not self.damage

    @property
    def profile(self) -> str:
        return self.header.profile if self.header else ""

    @property
    def library(self) -> str:
        return self.header.library if self.header else ""

    @property
    def chunk_count(self) -> int:
        """Intact chunks recovered."""
        return sum(1 for g in self._groups if g.chunk is not None)

    @property
    def message_count(self) -> int:
        """Messages that will be yielded (unknown channels excluded)."""
        return sum(self.counts().values())

    @property
    def start_time_ns(self) -> int | None:
        return min((g.start_time for g in self._groups if g.count), default=None)

    @property
    def end_time_ns(self) -> int | None:
        return max((g.end_time for g in self._groups if g.count), default=None)

    @property
    def duration_ns(self) -> int:
        start, end = self.start_time_ns, self.end_time_ns
        return 0 if start is None or end is None else end - start

    def _type_of(self, channel: mr.Channel) -> tuple[str, str]:
        schema = self.schemas.get(channel.schema_id)
        return (schema.name, schema.encoding) if schema else ("", "")

    def topics(self) -> dict[str, TopicInfo]:
        """Topics in channel-id order with the message counts actually recovered."""
        out: dict[str, TopicInfo] = {}
        for cid in sorted(self.channels):
            ch = self.channels[cid]
            n = self._channel_counts.get(cid, 0)
            if ch.topic in out:
                prev = out[ch.topic]
                out[ch.topic] = replace(prev, message_count=prev.message_count + n)
                continue
            type_name, encoding = self._type_of(ch)
            out[ch.topic] = TopicInfo(ch.topic, type_name, n,
                                      ch.metadata.get("offered_qos_profiles", ""),
                                      ch.metadata.get("topic_type_hash", ""),
                                      ch.message_encoding, encoding)
        return out

    def counts(self) -> dict[str, int]:
        """Recovered messages per topic."""
        return {name: t.message_count for name, t in self.topics().items()}

    def metadata(self) -> dict[str, str]:
        """The run parameters (last ``nh_run`` record), or {} if there is none."""
        runs = self._metadata.get(RUN_RECORD_NAME)
        return dict(runs[-1]) if runs else {}

    def metadata_records(self) -> dict[str, list[dict[str, str]]]:
        """Every Metadata record found, by name, in file order."""
        return {k: [dict(m) for m in v] for k, v in self._metadata.items()}

    def rosbag2_metadata(self) -> dict[str, object] | None:
        """The last ``rosbag2`` record's ``serialized_metadata``, parsed (None if absent)."""
        return self._rosbag2

    def damage_report(self) -> str:
        """One line per damage item (empty when intact)."""
        return "\n".join(f"[{d.kind}] {d.detail}" for d in self.damage)

    # ------------------------------------------------------------------ messages
    def _group_messages(
        self, group: _Group, wanted: dict[int, tuple[str, str]]
    ) -> Iterator[BagMessage]:
        buf = self._buf
        if group.chunk is None:
            records = (mr.read_record(buf, off, self.size) for off in group.loose)
        else:
            rec = mr.read_record(buf, group.offset, self.size)
            c = group.chunk
            body = rec.content[c.records_offset : c.records_offset + c.records_length]
            data = mr.decompress(c.compression, body, c.uncompressed_size)
            records = mr.iter_records(data, 0, group.inner_limit)
        for inner in records:
            if inner.opcode != mr.Op.MESSAGE:
                continue
            head, payload = mr.message_payload(inner)
            target = wanted.get(head.channel_id)
            if target is not None:
                yield BagMessage(target[0], target[1], head.log_time, payload)

    def messages(
        self, topics: Iterable[str] | None = None, *, log_time_order: bool = True
    ) -> Iterator[BagMessage]:
        """Recovered messages, by log time (ties in file order) or in file order."""
        chosen = None if topics is None else set(topics)
        wanted = {
            cid: (ch.topic, self._type_of(ch)[0])
            for cid, ch in self.channels.items()
            if chosen is None or ch.topic in chosen
        }
        groups = [g for g in self._groups if g.count]
        if not log_time_order:
            for group in groups:
                yield from self._group_messages(group, wanted)
            return
        order = sorted(groups, key=lambda g: (g.start_time, g.offset))
        heap: list[tuple[int, int, int, BagMessage]] = []
        k = 0
        while k < len(order) or heap:
            while k < len(order) and (not heap or order[k].start_time <= heap[0][0]):
                group = order[k]
                k += 1
                for seq, msg in enumerate(self._group_messages(group, wanted)):
                    heapq.heappush(heap, (msg.log_time_ns, group.offset, seq, msg))
            if heap:
                yield heapq.heappop(heap)[3]

    def __iter__(self) -> Iterator[BagMessage]:
        return self.messages()

    @property
    def typestore(self) -> object:
        """The deserializing typestore, extended with types parsed from the bag's schemas."""
        if not self._types_ready:
            if self._typestore is None:
                from rosbags.typesys import Stores, get_typestore

                self._typestore = get_typestore(Stores.ROS2_JAZZY)
            for schema in self.schemas.values():
                try:
                    _, conflicts = register_schema_types(
                        self._typestore, schema.name, schema.encoding,
                        schema.data.decode("utf-8"))
                except Exception as exc:  # noqa: BLE001 - any parser failure is reported
                    first = (str(exc).strip().splitlines() or [""])[0]
                    self.schema_problems[schema.name] = f"{type(exc).__name__}: {first}"
                    continue
                for name in conflicts:
                    self.schema_problems[name] = (
                        "the bag's definition differs from the typestore's; decoding uses "
                        "the typestore's")
            self._types_ready = True
        return self._typestore

    def deserialize(self, data: bytes, type_name: str) -> object:
        """Decode one CDR payload with the bag's typestore."""
        store = self.typestore
        if type_name not in store.fielddefs:  # type: ignore[attr-defined]
            with suppress(ValueError):
                type_name = normalize(type_name)  # "pkg/Type" schema names
        if type_name not in store.fielddefs:  # type: ignore[attr-defined]
            why = self.schema_problems.get(type_name, "no schema for it in the bag")
            raise KeyError(f"cannot deserialize {type_name!r}: {why}")
        return store.deserialize_cdr(data, type_name)  # type: ignore[attr-defined]

    def decoded(
        self, topics: Iterable[str] | None = None, *, log_time_order: bool = True
    ) -> Iterator[tuple[str, str, int, object]]:
        """Like ``messages`` but with the payload deserialized."""
        for msg in self.messages(topics, log_time_order=log_time_order):
            yield msg.topic, msg.type_name, msg.log_time_ns, self.deserialize(msg.data,
                                                                                msg.type_name)

    def close(self) -> None:
        """Release the file mapping."""
        buf, self._buf = self._buf, b""
        if isinstance(buf, mmap.mmap):
            buf.close()

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_bag(path: str | os.PathLike[str], typestore: object | None = None) -> Bag:
    """Open a bag (an ``.mcap`` file, a rosbag2 bag directory or a run directory, see
    ``layout.resolve_mcap``); ``typestore`` (rosbags) defaults to Jazzy plus the bag's
    own schemas."""
    return Bag(path, typestore)
