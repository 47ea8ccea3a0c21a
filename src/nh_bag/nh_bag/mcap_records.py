"""MCAP record framing and field layouts, parsed straight from the spec (https://mcap.dev/spec).

Deliberately independent of the ``mcap`` package that writes our files, so that
``check.py`` and the recovering reader validate the bytes rather than trust the writer:
``mcap.records`` declares the same records, but decoding with the library that encoded
them would accept whatever that library gets wrong (and its readers raise on the
damaged files the reader must recover). :class:`RecordStream` is the one walk over a
file's records; the reader and the checker consume it with their own policies.
Every record is ``opcode:u8 | length:u64 | content``; integers are little-endian,
strings are ``u32 length + UTF-8``, maps and arrays are ``u32 byte length + entries``.

Size: one module because it is the spec's record table: each opcode's layout (a
dataclass) beside the one :func:`parse` that decodes it, and the framing
(``RecordStream``, ``Cursor``) they all share; the checker and the reader use it as one
whole, and splitting the table would only separate a record from its parser.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from enum import IntEnum

import lz4.frame
import zstandard

MAGIC = b"\x89MCAP0\r\n"
RECORD_PREFIX = 9  # opcode (1) + content length (8)
FOOTER_CONTENT = 20  # summary_start u64, summary_offset_start u64, summary_crc u32
FOOTER_AND_MAGIC = RECORD_PREFIX + FOOTER_CONTENT + len(MAGIC)


class Op(IntEnum):
    """Record opcodes."""

    HEADER = 0x01
    FOOTER = 0x02
    SCHEMA = 0x03
    CHANNEL = 0x04
    MESSAGE = 0x05
    CHUNK = 0x06
    MESSAGE_INDEX = 0x07
    CHUNK_INDEX = 0x08
    ATTACHMENT = 0x09
    ATTACHMENT_INDEX = 0x0A
    STATISTICS = 0x0B
    METADATA = 0x0C
    METADATA_INDEX = 0x0D
    SUMMARY_OFFSET = 0x0E
    DATA_END = 0x0F


def op_name(opcode: int) -> str:
    """Readable name of an opcode (unknown ones as hex)."""
    try:
        return Op(opcode).name.title().replace("_", "")
    except ValueError:
        return f"opcode 0x{opcode:02x}"


DATA_SECTION_OPS = frozenset(
    {Op.SCHEMA, Op.CHANNEL, Op.MESSAGE, Op.CHUNK, Op.MESSAGE_INDEX, Op.ATTACHMENT, Op.METADATA}
)
SUMMARY_OPS = frozenset(
    {
        Op.SCHEMA,
        Op.CHANNEL,
        Op.CHUNK_INDEX,
        Op.ATTACHMENT_INDEX,
        Op.METADATA_INDEX,
        Op.STATISTICS,
        Op.SUMMARY_OFFSET,
    }
)
CHUNK_OPS = frozenset({Op.SCHEMA, Op.CHANNEL, Op.MESSAGE})
COMPRESSIONS = ("", "zstd", "lz4")


class RecordError(ValueError):
    """A record's content does not fit its declared layout."""


class TruncatedRecord(RecordError):
    """A record's declared length runs past the end of the available bytes."""

    def __init__(self, offset: int, opcode: int, declared: int, available: int) -> None:
        self.offset, self.opcode, self.declared, self.available = (
            offset,
            opcode,
            declared,
            available,
        )
        what = (
            "is cut off inside its 9-byte opcode+length prefix"
            if declared < 0
            else f"declares {declared} content bytes, only {available} present"
        )
        super().__init__(f"{op_name(opcode)} record at byte {offset} {what}")


@dataclass(frozen=True, slots=True)
class RawRecord:
    """One framed record: where it is and its content bytes."""

    opcode: int
    offset: int
    content: bytes | memoryview

    @property
    def end(self) -> int:
        """Offset just past the record."""
        return self.offset + RECORD_PREFIX + len(self.content)


_PREFIX = struct.Struct("<BQ")


def read_record(buf: bytes | memoryview, pos: int, end: int) -> RawRecord:
    """Frame the record at ``pos``; raises TruncatedRecord if it does not end by ``end``."""
    if end - pos < RECORD_PREFIX:
        opcode = buf[pos] if pos < end else 0
        raise TruncatedRecord(pos, opcode, -1, max(0, end - pos - 1))
    opcode, length = _PREFIX.unpack_from(buf, pos)
    start = pos + RECORD_PREFIX
    if length > end - start:
        raise TruncatedRecord(pos, opcode, length, end - start)
    return RawRecord(opcode, pos, buf[start : start + length])


def iter_records(buf: bytes | memoryview, pos: int, end: int):
    """Yield consecutive records in ``buf[pos:end]``; raises TruncatedRecord at a cut."""
    while pos < end:
        rec = read_record(buf, pos, end)
        yield rec
        pos = rec.end


@dataclass(frozen=True, slots=True)
class Unframed:
    """A place where the record stream cannot be framed: a record cut off by the end of
    the bytes (``kind`` "truncated", ``error`` says how) or an opcode no record has
    (``kind`` "opcode"). The stream stops there unless the consumer resumes it."""

    kind: str
    offset: int
    opcode: int
    error: TruncatedRecord | None = None


class RecordStream:
    """The one walk over an MCAP file's top-level records, shared by the recovering
    reader and the checker: framing, the invalid-opcode rule and the sections.

    Iterating gives, in file order, each :class:`RawRecord` together with the section
    it stands in -- "start" (the first record, which must be the Header), "data",
    "summary" (after DataEnd) or "after_footer" -- or an :class:`Unframed` event.
    After an ``Unframed`` the stream is exhausted; :meth:`resume` continues it at
    another offset (the reader resynchronises on the next good chunk; the checker
    reports and stops). What each consumer makes of a record stays with it.
    """

    def __init__(self, buf: bytes | memoryview, pos: int, end: int) -> None:
        self.buf, self.pos, self.end = buf, pos, end
        self.section = "start"

    def resume(self, pos: int) -> None:
        """Continue at ``pos`` (a record boundary the consumer found)."""
        self.pos = pos

    def __iter__(self) -> RecordStream:
        return self

    def __next__(self) -> tuple[RawRecord, str] | Unframed:
        pos = self.pos
        if pos >= self.end:
            raise StopIteration
        try:
            rec = read_record(self.buf, pos, self.end)
        except TruncatedRecord as exc:
            self.pos = self.end
            return Unframed("truncated", pos, exc.opcode, exc)
        op = rec.opcode
        if op == 0 or Op.DATA_END < op < 0x80:
            self.pos = self.end
            return Unframed("opcode", pos, op)
        self.pos = rec.end
        section = self.section
        if section == "start":
            self.section = "data"
        elif op == Op.DATA_END and section == "data":
            self.section = "summary"
        elif op == Op.FOOTER:
            self.section = "after_footer"
        return rec, section


class Cursor:
    """Bounds-checked little-endian field reader over one record's content."""

    __slots__ = ("buf", "pos", "end")

    def __init__(self, buf: bytes | memoryview, pos: int = 0, end: int | None = None) -> None:
        self.buf = buf
        self.pos = pos
        self.end = len(buf) if end is None else end

    def skip(self, n: int) -> int:
        """Advance over ``n`` bytes; returns where they start."""
        return self._take(n)

    def _take(self, n: int) -> int:
        if n < 0 or self.pos + n > self.end:
            raise RecordError(f"field of {n} bytes overruns record ({self.end - self.pos} left)")
        pos = self.pos
        self.pos += n
        return pos

    def unpack(self, fmt: struct.Struct) -> tuple:
        """Unpack a fixed-size struct."""
        return fmt.unpack_from(self.buf, self._take(fmt.size))

    def u16(self) -> int:
        return int.from_bytes(self.buf[self._take(2) : self.pos], "little")

    def u32(self) -> int:
        return int.from_bytes(self.buf[self._take(4) : self.pos], "little")

    def u64(self) -> int:
        return int.from_bytes(self.buf[self._take(8) : self.pos], "little")

    def raw(self, n: int) -> bytes:
        return bytes(self.buf[self._take(n) : self.pos])

    def string(self) -> str:
        data = self.raw(self.u32())
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise RecordError(f"string is not UTF-8: {exc}") from None

    def bytes32(self) -> bytes:
        return self.raw(self.u32())

    def sub(self, n: int) -> Cursor:
        """A cursor over the next ``n`` bytes (a map or array body)."""
        start = self._take(n)
        return Cursor(self.buf, start, start + n)

    def done(self) -> bool:
        return self.pos >= self.end

    def str_map(self) -> dict[str, str]:
        body = self.sub(self.u32())
        out: dict[str, str] = {}
        while not body.done():
            key = body.string()
            out[key] = body.string()
        return out

    def u16_u64_map(self) -> dict[int, int]:
        body = self.sub(self.u32())
        out: dict[int, int] = {}
        while not body.done():
            key = body.u16()
            out[key] = body.u64()
        return out


@dataclass(frozen=True, slots=True)
class Header:
    profile: str
    library: str


@dataclass(frozen=True, slots=True)
class Footer:
    summary_start: int
    summary_offset_start: int
    summary_crc: int


@dataclass(frozen=True, slots=True)
class Schema:
    id: int
    name: str
    encoding: str
    data: bytes


@dataclass(frozen=True, slots=True)
class Channel:
    id: int
    schema_id: int
    topic: str
    message_encoding: str
    metadata: dict[str, str]


@dataclass(frozen=True, slots=True)
class MessageHeader:
    """Message record fields; the payload is ``content[MESSAGE_FIXED:]``."""

    channel_id: int
    sequence: int
    log_time: int
    publish_time: int


MESSAGE_FIXED = 22
_MESSAGE = struct.Struct("<HIQQ")


@dataclass(frozen=True, slots=True)
class Chunk:
    """Chunk record fields; ``records_offset`` is relative to the record content."""

    message_start_time: int
    message_end_time: int
    uncompressed_size: int
    uncompressed_crc: int
    compression: str
    records_offset: int
    records_length: int


@dataclass(frozen=True, slots=True)
class MessageIndex:
    channel_id: int
    entries: list[tuple[int, int]]  # (log_time, offset in the uncompressed chunk records)


@dataclass(frozen=True, slots=True)
class ChunkIndex:
    message_start_time: int
    message_end_time: int
    chunk_start_offset: int
    chunk_length: int
    message_index_offsets: dict[int, int]
    message_index_length: int
    compression: str
    compressed_size: int
    uncompressed_size: int


@dataclass(frozen=True, slots=True)
class Attachment:
    log_time: int
    create_time: int
    name: str
    media_type: str
    data_length: int
    crc: int
    crc_ok: bool


@dataclass(frozen=True, slots=True)
class AttachmentIndex:
    offset: int
    length: int
    log_time: int
    create_time: int
    data_size: int
    name: str
    media_type: str


@dataclass(frozen=True, slots=True)
class Statistics:
    message_count: int
    schema_count: int
    channel_count: int
    attachment_count: int
    metadata_count: int
    chunk_count: int
    message_start_time: int
    message_end_time: int
    channel_message_counts: dict[int, int]


@dataclass(frozen=True, slots=True)
class Metadata:
    name: str
    metadata: dict[str, str]


@dataclass(frozen=True, slots=True)
class MetadataIndex:
    offset: int
    length: int
    name: str


@dataclass(frozen=True, slots=True)
class SummaryOffset:
    group_opcode: int
    group_start: int
    group_length: int


@dataclass(frozen=True, slots=True)
class DataEnd:
    data_section_crc: int


_STATS = struct.Struct("<QHIIIIQQ")
_CHUNK_FIXED = struct.Struct("<QQQI")
_SUMMARY_OFFSET = struct.Struct("<BQQ")
_FOOTER = struct.Struct("<QQI")


def parse(rec: RawRecord):
    """Parse a record's fields into its dataclass; raises RecordError on a bad layout.

    Trailing bytes beyond the known fields are allowed (the spec lets records grow).
    """
    cur = Cursor(rec.content)
    op = rec.opcode
    if op == Op.HEADER:
        return Header(cur.string(), cur.string())
    if op == Op.FOOTER:
        return Footer(*cur.unpack(_FOOTER))
    if op == Op.SCHEMA:
        return Schema(cur.u16(), cur.string(), cur.string(), cur.bytes32())
    if op == Op.CHANNEL:
        return Channel(cur.u16(), cur.u16(), cur.string(), cur.string(), cur.str_map())
    if op == Op.MESSAGE:
        return MessageHeader(*cur.unpack(_MESSAGE))
    if op == Op.CHUNK:
        start, end, size, crc = cur.unpack(_CHUNK_FIXED)
        compression = cur.string()
        length = cur.u64()
        offset = cur.skip(length)
        return Chunk(start, end, size, crc, compression, offset, length)
    if op == Op.MESSAGE_INDEX:
        channel_id = cur.u16()
        body = cur.sub(cur.u32())
        if (body.end - body.pos) % 16:
            raise RecordError("message index entries are not a multiple of 16 bytes")
        entries = list(struct.iter_unpack("<QQ", bytes(body.buf[body.pos : body.end])))
        return MessageIndex(channel_id, entries)
    if op == Op.CHUNK_INDEX:
        start, end, chunk_offset, chunk_length = cur.unpack(struct.Struct("<QQQQ"))
        offsets = cur.u16_u64_map()
        index_length = cur.u64()
        compression = cur.string()
        return ChunkIndex(
            start, end, chunk_offset, chunk_length, offsets, index_length, compression,
            cur.u64(), cur.u64(),
        )
    if op == Op.ATTACHMENT:
        log_time, create_time = cur.u64(), cur.u64()
        name, media_type = cur.string(), cur.string()
        length = cur.u64()
        cur.skip(length)
        crc_end = cur.pos
        crc = cur.u32()
        ok = crc == 0 or zlib.crc32(rec.content[:crc_end]) == crc
        return Attachment(log_time, create_time, name, media_type, length, crc, ok)
    if op == Op.ATTACHMENT_INDEX:
        offset, length, log_time, create_time, size = cur.unpack(struct.Struct("<QQQQQ"))
        return AttachmentIndex(offset, length, log_time, create_time, size, cur.string(),
                               cur.string())
    if op == Op.STATISTICS:
        fixed = cur.unpack(_STATS)
        return Statistics(*fixed, cur.u16_u64_map())
    if op == Op.METADATA:
        return Metadata(cur.string(), cur.str_map())
    if op == Op.METADATA_INDEX:
        return MetadataIndex(cur.u64(), cur.u64(), cur.string())
    if op == Op.SUMMARY_OFFSET:
        return SummaryOffset(*cur.unpack(_SUMMARY_OFFSET))
    if op == Op.DATA_END:
        return DataEnd(cur.u32())
    raise RecordError(f"no layout for {op_name(op)}")


def message_payload(rec: RawRecord) -> tuple[MessageHeader, bytes]:
    """Fast path for Message records: header fields and the payload bytes."""
    if len(rec.content) < MESSAGE_FIXED:
        raise RecordError(f"Message record of {len(rec.content)} bytes is shorter than 22")
    return MessageHeader(*_MESSAGE.unpack_from(rec.content, 0)), bytes(
        rec.content[MESSAGE_FIXED:]
    )


class DecompressError(RecordError):
    """Chunk records could not be decompressed."""


def decompress(compression: str, data: bytes | memoryview, uncompressed_size: int) -> bytes:
    """Decompress chunk records; the output is bounded by the declared size."""
    try:
        if compression == "":
            return bytes(data)
        if compression == "zstd":
            framed = zstandard.frame_content_size(bytes(data[:18]))
            if framed not in (-1, uncompressed_size):
                raise DecompressError(
                    f"zstd frame holds {framed} bytes, chunk header says {uncompressed_size}"
                )
            return zstandard.ZstdDecompressor().decompress(
                bytes(data), max_output_size=max(uncompressed_size, 1)
            )
        if compression == "lz4":
            return lz4.frame.decompress(bytes(data))
    except (zstandard.ZstdError, RuntimeError, ValueError, MemoryError, OverflowError) as exc:
        if isinstance(exc, DecompressError):
            raise
        raise DecompressError(f"{compression} decompression failed: {exc!r}") from None
    raise DecompressError(f"unsupported chunk compression {compression!r}")


def read_footer(buf: bytes | memoryview) -> tuple[int, Footer] | None:
    """The footer record and its offset, if the file ends with footer + magic."""
    size = len(buf)
    if size < len(MAGIC) * 2 + FOOTER_AND_MAGIC - len(MAGIC) or buf[size - 8 :] != MAGIC:
        return None
    pos = size - FOOTER_AND_MAGIC
    opcode, length = _PREFIX.unpack_from(buf, pos)
    if opcode != Op.FOOTER or length != FOOTER_CONTENT:
        return None
    return pos, Footer(*_FOOTER.unpack_from(buf, pos + RECORD_PREFIX))


def summary_crc(buf: bytes | memoryview, footer_pos: int, footer: Footer) -> int:
    """CRC32 from the summary start through the footer's summary_offset_start field."""
    start = footer.summary_start or footer_pos
    return zlib.crc32(buf[start : footer_pos + RECORD_PREFIX + 16])
