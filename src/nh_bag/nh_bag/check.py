"""Independent structural validation of a rosbag2 MCAP file (``python -m nh_bag.check``).

Parses every byte with our own spec-level parser (``mcap_records``), never with the
``mcap`` package that wrote the file, and checks: magic at both ends; record framing and
placement (Header first, data section, DataEnd, summary, Footer last); every chunk's
decompression, declared size and CRC32; message times against chunk bounds; message
indexes against the messages they point at; the data-section and summary CRCs; summary
statistics against the real counts; chunk, metadata and attachment indexes against the
records they point at; summary offsets against the summary groups; schema/channel
records (ros2 profile: ``ros2msg`` schemas named ``pkg/msg/Type``, ``cdr`` channels with
``offered_qos_profiles`` and ``topic_type_hash``); and the ``rosbag2`` metadata record's
YAML against the actual contents; and every message decoded with its channel's own
schema (rosbags' CDR deserializer, strict UTF-8): a message that is valid CDR but does not
decode (bad UTF-8, a length beyond the end) is an ``undecodable`` error naming its topic,
count and first offset -- readers such as ``mcap_ros2`` raise on it.  Given a rosbag2
bag directory (or a run directory), the ``.mcap`` it lists is checked and so is
``metadata.yaml`` (rosbag2's format, the same counts, topics, QoS, times and ``files`` as
the file).  Exit status 1 when any error is found.

Size: one module because it is one walker: a single ``_Checker`` pass over the file's
records collects the facts (chunks, message indexes, schemas, channels, counts) that the
summary, statistics and metadata checks then compare against, so every check reads the
same state. It stays apart from the writer and the reader on purpose (it parses with
``mcap_records`` only), and the record layouts are already in that module.
"""

from __future__ import annotations

import re
import sys
import zlib
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from . import mcap_records as mr
from .bag_metadata import RECORD_KEY, RECORD_NAME, RUN_RECORD_NAME, parse_bag_metadata
from .layout import METADATA_FILE, read_metadata_yaml, resolve_mcap
from .qos import parse_offered_qos_profiles

_TYPE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg|srv|action)/[A-Za-z][A-Za-z0-9_]*$")
_TYPE_HASH = re.compile(r"^RIHS01_[0-9a-f]{64}$")


@dataclass(frozen=True)
class Finding:
    """One result of the check."""

    severity: str  # "error" or "warning"
    kind: str
    offset: int | None
    message: str

    def __str__(self) -> str:
        where = "" if self.offset is None else f" @{self.offset}"
        return f"{self.severity.upper()} [{self.kind}]{where}: {self.message}"


@dataclass
class StructureReport:
    """All findings plus the facts established about the file."""

    path: str
    size: int
    findings: list[Finding] = field(default_factory=list)
    facts: dict[str, object] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.errors()

    def errors(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == "error"]

    def warnings(self) -> list[Finding]:
        return [f for f in self.findings if f.severity == "warning"]

    def kinds(self) -> set[str]:
        """Kinds of the errors found."""
        return {f.kind for f in self.errors()}

    def format(self) -> str:
        """Human-readable report."""
        lines = [f"{self.path}: {self.size} bytes"]
        lines += [f"  {k}: {v}" for k, v in self.facts.items()]
        lines += [f"  {f}" for f in self.findings]
        verdict = "OK" if self.ok else f"DAMAGED ({len(self.errors())} errors)"
        lines.append(f"  result: {verdict}, {len(self.warnings())} warnings")
        return "\n".join(lines)


@dataclass
class _ChunkFacts:
    record: mr.RawRecord
    head: mr.Chunk | None = None
    counts: Counter[int] = field(default_factory=Counter)
    messages: dict[int, tuple[int, int]] = field(default_factory=dict)  # offset -> (ch, t)
    start: int | None = None
    end: int | None = None
    indexes: dict[int, tuple[int, mr.MessageIndex]] = field(default_factory=dict)
    index_bytes: int = 0
    valid: bool = False  # decompressed with the right size and CRC


class _Checker:
    def __init__(self, path: Path) -> None:
        self.buf = path.read_bytes()
        self.report = StructureReport(str(path), len(self.buf))
        self.schemas: dict[int, mr.Schema] = {}
        self.channels: dict[int, mr.Channel] = {}
        self.chunks: dict[int, _ChunkFacts] = {}
        self.metadata: dict[int, tuple[mr.Metadata, int]] = {}
        self.attachments: dict[int, tuple[mr.Attachment, int]] = {}
        self.summary: list[mr.RawRecord] = []
        self.data_end: int | None = None
        self.footer: tuple[int, mr.Footer] | None = None
        self.counts: Counter[int] = Counter()
        self.times: list[int] = []
        self.bad_cdr = 0
        self.decoded = 0
        self.undecodable: Counter[int] = Counter()  # channel id -> messages
        self.first_undecodable: dict[int, tuple[int, str]] = {}  # channel -> (offset, why)
        self._decoders: dict[int, object] = {}  # schema id -> deserialize(bytes) or None
        self._typestore = None

    def err(self, kind: str, offset: int | None, message: str) -> None:
        self.report.findings.append(Finding("error", kind, offset, message))

    def warn(self, kind: str, offset: int | None, message: str) -> None:
        self.report.findings.append(Finding("warning", kind, offset, message))

    # ------------------------------------------------------------------ framing
    def run(self) -> StructureReport:
        buf, size = self.buf, len(self.buf)
        if buf[:8] != mr.MAGIC:
            self.err("magic", 0, "leading magic is not \\x89MCAP0\\r\\n")
            return self.report
        end = size
        if buf[-8:] != mr.MAGIC or size < 16:
            self.err("magic", max(size - 8, 0), "trailing magic missing (file truncated?)")
        else:
            end = size - 8
        self.walk(8, end)
        if self.footer is None:
            self.err("footer", end, "no Footer record")
        self.check_summary()
        self.check_ros2()
        self.check_rosbag2_metadata()
        self.report.facts.update(self.facts())
        return self.report

    def walk(self, pos: int, end: int) -> None:
        """Every top-level record, checked for its section (the shared RecordStream
        frames them); stops at the first place the stream cannot be framed."""
        last_chunk: _ChunkFacts | None = None
        stream = mr.RecordStream(self.buf, pos, end)
        for event in stream:
            if isinstance(event, mr.Unframed):
                at = event.offset
                if event.kind == "truncated":
                    self.err("truncated", at, f"{event.error}; the file stops at byte {end}")
                    return
                if stream.section == "start":  # not even the first record frames
                    self.err("header", at, f"first record is {mr.op_name(event.opcode)}, "
                             "not Header")
                self.err("framing", at, f"invalid opcode 0x{event.opcode:02x}; cannot frame "
                         "further")
                return
            rec, section = event
            op, at = rec.opcode, rec.offset
            if section == "start":
                if op == mr.Op.HEADER:
                    self.take_header(rec)
                    continue
                self.err("header", at, f"first record is {mr.op_name(op)}, not Header")
                section = "data"
            if op >= 0x80:
                self.warn("opcode", at, f"private opcode 0x{op:02x} skipped")
            elif section == "data":
                if op == mr.Op.MESSAGE_INDEX:
                    if last_chunk is None:
                        self.err("message_index", at, "MessageIndex not preceded by a Chunk")
                    else:
                        self.take_message_index(rec, last_chunk)
                    continue
                last_chunk = None
                if op == mr.Op.DATA_END:
                    self.take_data_end(rec)
                elif op == mr.Op.FOOTER:
                    self.err("data_end", at, "Footer reached without a DataEnd record")
                    self.take_footer(rec, end)
                elif op not in mr.DATA_SECTION_OPS:
                    self.err("placement", at, f"{mr.op_name(op)} in the data section")
                else:
                    last_chunk = self.take_data(rec)
            elif section == "summary":
                if op == mr.Op.FOOTER:
                    self.take_footer(rec, end)
                elif op not in mr.SUMMARY_OPS:
                    self.err("placement", at, f"{mr.op_name(op)} in the summary section")
                else:
                    self.summary.append(rec)
            else:
                self.err("placement", at, f"{mr.op_name(op)} after the Footer")

    def parse(self, rec: mr.RawRecord, where: int | None = None):
        try:
            return mr.parse(rec)
        except mr.RecordError as exc:
            self.err("record", rec.offset if where is None else where,
                     f"{mr.op_name(rec.opcode)}: {exc}")
            return None

    def parsed(self, recs: list[mr.RawRecord]) -> list:
        """The records that parse (failures are reported by ``parse``)."""
        return [item for item in map(self.parse, recs) if item is not None]

    def take_header(self, rec: mr.RawRecord) -> None:
        head = self.parse(rec)
        if head is None:
            return
        self.report.facts["profile"] = head.profile
        self.report.facts["library"] = head.library
        if head.profile != "ros2":
            self.err("profile", rec.offset, f"profile is {head.profile!r}, not 'ros2'")

    def take_definition(self, rec: mr.RawRecord, where: int) -> None:
        item = self.parse(rec, where)
        if item is None:
            return
        table = self.schemas if rec.opcode == mr.Op.SCHEMA else self.channels
        prev = table.get(item.id)
        if prev is not None and prev != item:
            self.err("definition", where, f"{mr.op_name(rec.opcode)} id {item.id} redefined "
                     "with different content")
        if rec.opcode == mr.Op.SCHEMA and item.id == 0:
            self.err("definition", where, "Schema id 0 is reserved")
        table.setdefault(item.id, item)

    def take_data(self, rec: mr.RawRecord) -> _ChunkFacts | None:
        op = rec.opcode
        if op == mr.Op.CHUNK:
            facts = _ChunkFacts(rec)
            self.chunks[rec.offset] = facts
            self.check_chunk(facts)
            return facts
        if op in (mr.Op.SCHEMA, mr.Op.CHANNEL):
            self.take_definition(rec, rec.offset)
        elif op == mr.Op.MESSAGE:
            self.take_message(rec, rec.offset, None)
        elif op == mr.Op.METADATA:
            meta = self.parse(rec)
            if meta is not None:
                self.metadata[rec.offset] = (meta, rec.end - rec.offset)
        elif op == mr.Op.ATTACHMENT:
            att = self.parse(rec)
            if att is not None:
                self.attachments[rec.offset] = (att, rec.end - rec.offset)
                if not att.crc_ok:
                    self.err("attachment_crc", rec.offset, f"attachment {att.name!r}: CRC mismatch")
        return None

    def take_message(self, rec: mr.RawRecord, where: int, chunk: _ChunkFacts | None) -> None:
        try:
            head, payload = mr.message_payload(rec)
        except mr.RecordError as exc:
            self.err("record", where, str(exc))
            return
        if head.channel_id not in self.channels:
            self.err("channel", where, f"message on channel {head.channel_id} before (or "
                     "without) its Channel record")
        if len(payload) < 4 or payload[0] != 0 or payload[1] > 0x0B:
            self.bad_cdr += 1
        else:
            self.decode(head.channel_id, payload, where)
        self.counts[head.channel_id] += 1
        self.times.append(head.log_time)
        if chunk is not None:
            chunk.counts[head.channel_id] += 1
            chunk.messages[rec.offset] = (head.channel_id, head.log_time)
            chunk.start = head.log_time if chunk.start is None else min(chunk.start, head.log_time)
            chunk.end = head.log_time if chunk.end is None else max(chunk.end, head.log_time)

    def _decoder(self, schema_id: int):
        """deserialize(payload) for a schema (rosbags, the schema's own text), or None when
        the schema does not parse (reported by ``check_ros2``/here once)."""
        if schema_id in self._decoders:
            return self._decoders[schema_id]
        schema = self.schemas.get(schema_id)
        decoder = None
        if schema is not None and schema.encoding in ("ros2msg", "ros2idl"):
            from rosbags.typesys import Stores, get_typestore

            from .message_definition import register_schema_types

            if self._typestore is None:
                self._typestore = get_typestore(Stores.EMPTY)
            store = self._typestore
            try:
                register_schema_types(store, schema.name, schema.encoding,
                                      schema.data.decode())
                name = schema.name

                def decoder(payload: bytes, store=store, name=name) -> object:
                    return store.deserialize_cdr(payload, name)
            except Exception as exc:  # noqa: BLE001 - any unparsable schema text
                self.err("schema", None, f"schema {schema.name}: its definition does not "
                         f"parse, its messages are not decoded: {exc}")
                decoder = None
        self._decoders[schema_id] = decoder
        return decoder

    def decode(self, channel_id: int, payload: bytes, where: int) -> None:
        ch = self.channels.get(channel_id)
        decoder = self._decoder(ch.schema_id) if ch is not None else None
        if decoder is None:
            return
        try:
            decoder(bytes(payload))
        except Exception as exc:  # noqa: BLE001 - whatever the bytes make the decoder raise
            self.undecodable[channel_id] += 1
            self.first_undecodable.setdefault(channel_id, (where, f"{type(exc).__name__}: "
                                                                  f"{exc}"[:200]))
            return
        self.decoded += 1

    def check_chunk(self, facts: _ChunkFacts) -> None:
        rec = facts.record
        at = rec.offset
        head = self.parse(rec)
        if head is None:
            return
        facts.head = head
        if head.compression not in mr.COMPRESSIONS:
            self.err("chunk", at, f"chunk compression {head.compression!r} is not '', zstd, lz4")
            return
        body = rec.content[head.records_offset : head.records_offset + head.records_length]
        try:
            data = mr.decompress(head.compression, body, head.uncompressed_size)
        except mr.DecompressError as exc:
            self.err("chunk", at, f"chunk: {exc}")
            return
        if len(data) != head.uncompressed_size:
            self.err("chunk_size", at, f"chunk decompresses to {len(data)} bytes, header says "
                     f"{head.uncompressed_size}")
            return
        if head.uncompressed_crc == 0:
            self.warn("chunk_crc", at, "chunk CRC not set (0); contents unverifiable")
        elif zlib.crc32(data) != head.uncompressed_crc:
            self.err("chunk_crc", at, f"chunk CRC mismatch: header {head.uncompressed_crc:#010x},"
                     f" contents {zlib.crc32(data):#010x}")
            return
        facts.valid = True
        try:
            for inner in mr.iter_records(data, 0, len(data)):
                if inner.opcode == mr.Op.MESSAGE:
                    self.take_message(inner, at, facts)
                elif inner.opcode in mr.CHUNK_OPS:
                    self.take_definition(inner, at)
                else:
                    self.err("placement", at, f"{mr.op_name(inner.opcode)} inside a chunk "
                             f"(chunk offset {inner.offset})")
        except mr.TruncatedRecord as exc:
            self.err("chunk_records", at, f"chunk records: {exc}")
        if facts.start is not None and (head.message_start_time, head.message_end_time) != (
            facts.start, facts.end
        ):
            self.err("chunk_times", at, f"chunk header times {head.message_start_time}.."
                     f"{head.message_end_time} but messages span {facts.start}..{facts.end}")

    def take_message_index(self, rec: mr.RawRecord, chunk: _ChunkFacts) -> None:
        index = self.parse(rec)
        chunk.index_bytes += rec.end - rec.offset
        if index is None:
            return
        at = rec.offset
        if index.channel_id in chunk.indexes:
            self.err("message_index", at, f"second MessageIndex for channel {index.channel_id}")
        chunk.indexes[index.channel_id] = (at, index)
        if not chunk.valid:
            return
        pointed = 0
        for log_time, offset in index.entries:
            target = chunk.messages.get(offset)
            if target != (index.channel_id, log_time):
                self.err("message_index", at, f"entry (t={log_time}, offset={offset}) of "
                         f"channel {index.channel_id} does not point at such a message")
                return
            pointed += 1
        if pointed != chunk.counts.get(index.channel_id, 0):
            self.err("message_index", at, f"channel {index.channel_id}: index lists {pointed}"
                     f" messages, chunk holds {chunk.counts.get(index.channel_id, 0)}")

    def take_data_end(self, rec: mr.RawRecord) -> None:
        self.data_end = rec.offset
        end = self.parse(rec)
        if end is None:
            return
        if end.data_section_crc == 0:
            self.warn("data_crc", rec.offset, "data section CRC not set (0)")
        elif zlib.crc32(self.buf[: rec.offset]) != end.data_section_crc:
            self.err("data_crc", rec.offset, "data section CRC mismatch")

    def take_footer(self, rec: mr.RawRecord, end: int) -> None:
        footer = self.parse(rec)
        if footer is None:
            return
        self.footer = (rec.offset, footer)
        if rec.end != end:
            self.err("footer", rec.offset, "Footer is not the last record before the magic")
        if footer.summary_crc == 0:
            self.warn("summary_crc", rec.offset, "summary CRC not set (0)")
        elif mr.summary_crc(self.buf, rec.offset, footer) != footer.summary_crc:
            self.err("summary_crc", rec.offset, "summary CRC mismatch")

    # ------------------------------------------------------------------ summary
    def check_summary(self) -> None:
        for facts in self.chunks.values():
            self.check_chunk_indexes_present(facts)
        if self.footer is None or self.data_end is None:
            return
        footer_at, footer = self.footer
        first = self.summary[0].offset if self.summary else 0
        if footer.summary_start != first:
            self.err("footer", footer_at, f"summary_start {footer.summary_start} but the "
                     f"summary begins at {first or 'nothing'}")
        if not self.summary:
            self.err("summary", footer_at, "no summary section (rosbag2 needs its Statistics)")
            return
        by_op: dict[int, list[mr.RawRecord]] = defaultdict(list)
        for rec in self.summary:
            by_op[rec.opcode].append(rec)
        self.check_summary_definitions(by_op)
        self.check_statistics(by_op.get(mr.Op.STATISTICS, []))
        self.check_chunk_indexes(by_op.get(mr.Op.CHUNK_INDEX, []))
        self.check_indexes(by_op.get(mr.Op.METADATA_INDEX, []), self.metadata, "metadata")
        self.check_indexes(by_op.get(mr.Op.ATTACHMENT_INDEX, []), self.attachments,
                           "attachment")
        self.check_summary_offsets(by_op.get(mr.Op.SUMMARY_OFFSET, []), footer_at, footer)

    def check_chunk_indexes_present(self, facts: _ChunkFacts) -> None:
        if not facts.valid or not facts.counts:
            return
        missing = set(facts.counts) - set(facts.indexes)
        if facts.indexes and missing:
            self.err("message_index", facts.record.offset, f"chunk has no MessageIndex for "
                     f"channels {sorted(missing)}")
        elif not facts.indexes:
            self.warn("message_index", facts.record.offset, "chunk has no message indexes")

    def check_summary_definitions(self, by_op: dict[int, list[mr.RawRecord]]) -> None:
        for op, table in ((mr.Op.SCHEMA, self.schemas), (mr.Op.CHANNEL, self.channels)):
            for rec in by_op.get(op, []):
                item = self.parse(rec)
                if item is None:
                    continue
                if item.id in table and table[item.id] != item:
                    self.err("definition", rec.offset, f"summary {mr.op_name(op)} {item.id} "
                             "differs from the data section's")
                table.setdefault(item.id, item)
        repeated = {c.id for c in self.parsed(by_op.get(mr.Op.CHANNEL, []))}
        for cid in sorted(set(self.channels) - repeated):
            self.warn("definition", None, f"channel {cid} is not repeated in the summary")

    def check_statistics(self, recs: list[mr.RawRecord]) -> None:
        if len(recs) != 1:
            self.err("statistics", None, f"{len(recs)} Statistics records in the summary "
                     "(need exactly 1)")
            if not recs:
                return
        stats = self.parse(recs[0])
        if stats is None:
            return
        actual = {
            "message_count": sum(self.counts.values()),
            "schema_count": len(self.schemas),
            "channel_count": len(self.channels),
            "attachment_count": len(self.attachments),
            "metadata_count": len(self.metadata),
            "chunk_count": len(self.chunks),
            "message_start_time": min(self.times, default=0),
            "message_end_time": max(self.times, default=0),
            "channel_message_counts": {k: v for k, v in self.counts.items() if v},
        }
        for key, value in actual.items():
            listed = getattr(stats, key)
            if listed == value:
                continue
            text = f"Statistics {key} = {listed}, file has {value}"
            if key in ("schema_count", "channel_count"):
                # libmcap (C++, used by rosbag2) counts only definitions it wrote to chunks.
                self.warn("statistics", recs[0].offset, text)
            else:
                self.err("statistics", recs[0].offset, text)

    def check_chunk_indexes(self, recs: list[mr.RawRecord]) -> None:
        indexed: set[int] = set()
        for rec in recs:
            idx = self.parse(rec)
            if idx is None:
                continue
            at = rec.offset
            facts = self.chunks.get(idx.chunk_start_offset)
            if facts is None:
                self.err("chunk_index", at, f"ChunkIndex points at byte {idx.chunk_start_offset}"
                         ", where no Chunk starts")
                continue
            if idx.chunk_start_offset in indexed:
                self.err("chunk_index", at, f"chunk at {idx.chunk_start_offset} indexed twice")
            indexed.add(idx.chunk_start_offset)
            rec_len = facts.record.end - facts.record.offset
            head = facts.head
            expect = {"chunk_length": rec_len, "message_index_length": facts.index_bytes}
            if head is not None:
                expect |= {
                    "message_start_time": head.message_start_time,
                    "message_end_time": head.message_end_time,
                    "compression": head.compression,
                    "compressed_size": head.records_length,
                    "uncompressed_size": head.uncompressed_size,
                }
            for key, value in expect.items():
                if getattr(idx, key) != value:
                    self.err("chunk_index", at, f"ChunkIndex for chunk at "
                             f"{idx.chunk_start_offset}: {key} = {getattr(idx, key)}, "
                             f"actual {value}")
            actual_offsets = {cid: off for cid, (off, _) in facts.indexes.items()}
            if idx.message_index_offsets != actual_offsets:
                self.err("chunk_index", at, f"ChunkIndex for chunk at {idx.chunk_start_offset}:"
                         f" message_index_offsets {idx.message_index_offsets} but the "
                         f"MessageIndex records are at {actual_offsets}")
        for offset in sorted(set(self.chunks) - indexed):
            self.err("chunk_index", offset, "chunk has no ChunkIndex in the summary")

    def check_indexes(self, recs: list[mr.RawRecord], records: dict, what: str) -> None:
        indexed: set[int] = set()
        for rec in recs:
            idx = self.parse(rec)
            if idx is None:
                continue
            target = records.get(idx.offset)
            if target is None:
                self.err(f"{what}_index", rec.offset, f"{what} index points at byte "
                         f"{idx.offset}, where no {what} record starts")
                continue
            item, length = target
            if idx.length != length or idx.name != item.name:
                self.err(f"{what}_index", rec.offset, f"{what} index ({idx.name!r}, "
                         f"{idx.length} bytes) disagrees with the record ({item.name!r}, "
                         f"{length} bytes)")
            indexed.add(idx.offset)
        for offset in sorted(set(records) - indexed):
            self.warn(f"{what}_index", offset, f"{what} record not indexed in the summary")

    def check_summary_offsets(self, recs: list[mr.RawRecord], footer_at: int,
                              footer: mr.Footer) -> None:
        starts = {r.offset: r for r in self.summary}
        if recs:
            if footer.summary_offset_start != recs[0].offset:
                self.err("summary_offset", footer_at, f"summary_offset_start "
                         f"{footer.summary_offset_start}, SummaryOffset records begin at "
                         f"{recs[0].offset}")
            tail = [r for r in self.summary if r.offset >= recs[0].offset]
            if any(r.opcode != mr.Op.SUMMARY_OFFSET for r in tail):
                self.err("summary_offset", recs[0].offset, "non-SummaryOffset records after "
                         "the first SummaryOffset")
        elif footer.summary_offset_start:
            self.err("summary_offset", footer_at, "summary_offset_start set but there are no "
                     "SummaryOffset records")
        for rec in recs:
            so = self.parse(rec)
            if so is None:
                continue
            if so.group_length == 0:
                continue
            pos, stop = so.group_start, so.group_start + so.group_length
            if pos not in starts:
                self.err("summary_offset", rec.offset, f"group {mr.op_name(so.group_opcode)} "
                         f"starts at {pos}, not at a summary record")
                continue
            while pos < stop and pos in starts and starts[pos].opcode == so.group_opcode:
                pos = starts[pos].end
            if pos != stop:
                self.err("summary_offset", rec.offset, f"group {mr.op_name(so.group_opcode)} "
                         f"{so.group_start}+{so.group_length} does not cover exactly a run of "
                         "such records")
        listed = {so.group_opcode for so in self.parsed(recs)}
        present = {r.opcode for r in self.summary} - {mr.Op.SUMMARY_OFFSET}
        for op in sorted(present - listed):
            self.warn("summary_offset", None, f"no SummaryOffset for the {mr.op_name(op)} group")

    # ------------------------------------------------------------------ ros2 conventions
    def check_ros2(self) -> None:
        for sid, schema in sorted(self.schemas.items()):
            if schema.encoding not in ("ros2msg", "ros2idl"):
                self.err("schema", None, f"schema {sid} encoding {schema.encoding!r} is not "
                         "ros2msg/ros2idl")
            if not _TYPE_NAME.match(schema.name):
                self.err("schema", None, f"schema {sid} name {schema.name!r} is not "
                         "pkg/msg/Type")
            if not schema.data:
                self.warn("schema", None, f"schema {schema.name} has no definition text")
        for cid, ch in sorted(self.channels.items()):
            label = f"channel {cid} ({ch.topic})"
            if ch.message_encoding != "cdr":
                self.err("channel", None, f"{label}: message encoding {ch.message_encoding!r}")
            if ch.schema_id not in self.schemas:
                self.err("channel", None, f"{label}: schema id {ch.schema_id} is not defined")
            try:
                parse_offered_qos_profiles(ch.metadata["offered_qos_profiles"])
            except KeyError:
                self.err("channel", None, f"{label}: no offered_qos_profiles metadata")
            except ValueError as exc:
                self.err("channel", None, f"{label}: {exc}")
            type_hash = ch.metadata.get("topic_type_hash")
            if type_hash is None:
                self.err("channel", None, f"{label}: no topic_type_hash metadata")
            elif not _TYPE_HASH.match(type_hash):
                self.warn("channel", None, f"{label}: topic_type_hash {type_hash!r} is not "
                          "RIHS01_<64 hex>")
        if self.bad_cdr:
            self.err("cdr", None, f"{self.bad_cdr} message payloads lack a CDR header")
        for cid, n in sorted(self.undecodable.items()):
            ch = self.channels[cid]
            where, why = self.first_undecodable[cid]
            schema = self.schemas.get(ch.schema_id)
            self.err("undecodable", where, f"{n} of {self.counts[cid]} messages on {ch.topic} "
                     f"do not decode as {schema.name if schema else '?'} (first at offset "
                     f"{where}: {why})")

    def check_rosbag2_metadata(self) -> None:
        records = [(at, m) for at, (m, _) in sorted(self.metadata.items())]
        runs = [m for _, m in records if m.name == RUN_RECORD_NAME]
        if not runs:
            self.warn("nh_run", None, "no nh_run metadata record (run parameters)")
        bags = [(at, m) for at, m in records if m.name == RECORD_NAME]
        if not bags:
            self.err("rosbag2_metadata", None, "no 'rosbag2' metadata record")
            return
        at, meta = bags[-1]
        if RECORD_KEY not in meta.metadata:
            self.err("rosbag2_metadata", at, f"'rosbag2' record lacks {RECORD_KEY!r}")
            return
        try:
            node = parse_bag_metadata(meta.metadata[RECORD_KEY])
        except ValueError as exc:
            self.err("rosbag2_metadata", at, str(exc))
            return
        self.compare_bag_metadata(at, node)

    def compare_bag_metadata(self, at: int, node: dict) -> None:
        def bad(message: str) -> None:
            self.err("rosbag2_metadata", at, message)

        if node.get("version") != 9:
            self.warn("rosbag2_metadata", at, f"metadata version {node.get('version')}, "
                      "Jazzy writes 9")
        if node.get("storage_identifier") != "mcap":
            bad(f"storage_identifier {node.get('storage_identifier')!r}, not 'mcap'")
        total = sum(self.counts.values())
        if node.get("message_count") != total:
            bad(f"message_count {node.get('message_count')}, file has {total}")
        if self.times:
            start, end = min(self.times), max(self.times)
            listed_start = (node.get("starting_time") or {}).get("nanoseconds_since_epoch")
            listed_dur = (node.get("duration") or {}).get("nanoseconds")
            if (listed_start, listed_dur) != (start, end - start):
                bad(f"starting_time/duration {listed_start}/{listed_dur}, messages give "
                    f"{start}/{end - start}")
        per_topic: Counter[str] = Counter()
        types: dict[str, str] = {}
        hashes: dict[str, str] = {}
        for cid, ch in self.channels.items():
            per_topic[ch.topic] += self.counts.get(cid, 0)
            schema = self.schemas.get(ch.schema_id)
            types[ch.topic] = schema.name if schema else ""
            hashes[ch.topic] = ch.metadata.get("topic_type_hash", "")
        listed: dict[str, object] = {}
        for item in node.get("topics_with_message_count") or []:
            try:
                meta = item["topic_metadata"]
                name = meta["name"]
                listed[name] = item["message_count"]
                if meta["type"] != types.get(name):
                    bad(f"topic {name}: type {meta['type']!r}, channel schema "
                        f"{types.get(name)!r}")
                if meta.get("serialization_format") != "cdr":
                    bad(f"topic {name}: serialization_format {meta.get('serialization_format')!r}")
                qos = meta.get("offered_qos_profiles")
                if node["version"] >= 9 and not isinstance(qos, list):
                    bad(f"topic {name}: offered_qos_profiles is not a YAML list (version 9)")
                elif node["version"] < 9 and not isinstance(qos, str):
                    bad(f"topic {name}: offered_qos_profiles is not a string (version < 9)")
                if meta.get("type_description_hash", "") != hashes.get(name, ""):
                    bad(f"topic {name}: type_description_hash differs from the channel's")
            except (KeyError, TypeError) as exc:
                bad(f"malformed topics_with_message_count entry ({exc!r})")
        if listed != dict(per_topic):
            bad(f"topics_with_message_count {listed} but the file has {dict(per_topic)}")
        if not node.get("relative_file_paths"):
            bad("relative_file_paths is empty")
        if not node.get("ros_distro"):
            self.warn("rosbag2_metadata", at, "ros_distro is empty")

    def check_metadata_yaml(self, bag_dir: Path, mcap: Path) -> None:
        """``metadata.yaml`` of the bag directory against the file (as the record is)."""
        where = str(bag_dir / METADATA_FILE)
        try:
            read_metadata_yaml(bag_dir)  # the rosbag2_bagfile_information wrapper
            node = parse_bag_metadata((bag_dir / METADATA_FILE).read_text())
        except (OSError, ValueError) as exc:
            self.err("metadata_yaml", None, f"{where}: {exc}")
            return
        before = len(self.report.findings)
        self.compare_bag_metadata(None, node)  # type: ignore[arg-type]
        for i in range(before, len(self.report.findings)):
            f = self.report.findings[i]
            if f.kind == "rosbag2_metadata":
                self.report.findings[i] = Finding(f.severity, "metadata_yaml", None,
                                                  f"{where}: {f.message}")
        if mcap.name not in (node.get("relative_file_paths") or []):
            self.err("metadata_yaml", None, f"{where}: relative_file_paths "
                     f"{node.get('relative_file_paths')} does not list {mcap.name}")
        files = node.get("files") or []
        entry = next((f for f in files if isinstance(f, dict) and f.get("path") == mcap.name),
                     None)
        if entry is None:
            self.err("metadata_yaml", None, f"{where}: files has no entry for {mcap.name}")
        elif entry.get("message_count") != sum(self.counts.values()):
            self.err("metadata_yaml", None, f"{where}: files[{mcap.name}].message_count "
                     f"{entry.get('message_count')}, file has {sum(self.counts.values())}")
        self.report.facts["metadata.yaml"] = "present, checked"

    def facts(self) -> dict[str, object]:
        topics: Counter[str] = Counter()
        for cid, ch in self.channels.items():
            topics[ch.topic] += self.counts.get(cid, 0)
        compressions = sorted({f.head.compression or "none" for f in self.chunks.values()
                               if f.head is not None})
        return {
            "chunks": len(self.chunks),
            "compression": ",".join(compressions) or "-",
            "messages": sum(self.counts.values()),
            "decoded": self.decoded,
            "undecodable": sum(self.undecodable.values()),
            "topics": dict(topics),
            "metadata records": [m.name for m, _ in self.metadata.values()],
            "summary": "present" if self.summary else "absent",
        }


def check_structure(path: str | Path) -> StructureReport:
    """Validate one MCAP file's structure (and a bag directory's ``metadata.yaml``); the
    report's ``ok`` is False on any error."""
    mcap = resolve_mcap(path)
    checker = _Checker(mcap)
    report = checker.run()
    bag_dir = mcap.parent
    if (bag_dir / METADATA_FILE).is_file():
        checker.check_metadata_yaml(bag_dir, mcap)
    return report


def main(argv: list[str] | None = None) -> int:
    """CLI: print the report of each FILE; exit 1 if any has errors."""
    args = sys.argv[1:] if argv is None else argv
    if not args or args[0] in ("-h", "--help"):
        print("usage: python -m nh_bag.check BAG [BAG ...]  (bag directories, run "
              "directories or .mcap files)")
        return 0 if args else 2
    status = 0
    for name in args:
        try:
            report = check_structure(name)
        except (OSError, FileNotFoundError) as exc:
            print(f"{name}: cannot read: {exc}")
            status = 1
            continue
        print(report.format())
        status |= 0 if report.ok else 1
    return status


if __name__ == "__main__":
    sys.exit(main())
