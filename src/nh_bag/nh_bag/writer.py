"""Write a rosbag2 MCAP bag (the layout of rosbag2_storage_mcap and rosbag2_cpp, Jazzy).

A path ending in ``.mcap`` is one file; any other path is a rosbag2 *bag directory*, as
``ros2 bag record -s mcap -o PATH`` writes it: ``PATH/PATH_0.mcap`` plus
``PATH/metadata.yaml`` (``rosbag2_bagfile_information``, the same BagMetadata as the
``rosbag2`` record), rewritten whenever a chunk is closed by ``flush_every_s`` and at close,
so a killed recorder leaves a directory that rosbags and ``ros2 bag info`` open.

What rosbag2's MCAP plugin writes (``mcap_storage.cpp``), and so do we: header profile
``ros2``; one Schema per message type (name ``pkg/msg/Type``, encoding ``ros2msg``, the
concatenated definition text); one Channel per topic (message encoding ``cdr``, metadata
``offered_qos_profiles`` and ``topic_type_hash``); Message payloads are the CDR bytes with
their 4-byte encapsulation header, ``log_time`` = receive time, ``publish_time`` = send
time; a ``rosbag2`` Metadata record (``serialized_metadata``) at open and again at close.

Where we differ on purpose: chunks are zstd-compressed with CRCs (rosbag2's default is
uncompressed without chunk CRCs; both are options of its storage config), sequence numbers
count per channel from 1 (rosbag2 writes 0), and a ``nh_run`` Metadata record carries the
run parameters.  Crash safety: every finished chunk goes straight to the OS (no user-space
buffering), ``flush_every_s`` closes a chunk after that many wall-clock seconds, so a
killed process loses at most the open chunk.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Mapping
from pathlib import Path

from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from .bag_metadata import (
    METADATA_FILE,
    RECORD_KEY,
    RECORD_NAME,
    RUN_RECORD_NAME,
    TopicEntry,
    build_bag_metadata,
    flatten_run_metadata,
    metadata_yaml,
    serialize_bag_metadata,
)
from .layout import storage_file_name
from .message_definition import message_definition_text
from .qos import parse_offered_qos_profiles, qos_profiles_yaml

DEFAULT_CHUNK_SIZE = 768 * 1024  # mcap C++ DefaultChunkSize, which rosbag2 uses
LIBRARY = f"nh_bag; {LIBRARY_IDENTIFIER}"
_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
    "": CompressionType.NONE,
}
_TYPE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg|srv|action)/[A-Za-z][A-Za-z0-9_]*$")
_TYPE_HASH = re.compile(r"^(RIHS01_[0-9a-f]{64})?$")


class _UnbufferedFile:
    """File sink for the mcap Writer: every write reaches the OS before returning."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:
            view = view[os.write(self._fd, view) :]
        self._pos += len(data)
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        """Nothing is buffered here."""

    def close(self) -> None:
        os.fsync(self._fd)
        os.close(self._fd)


class _Topic:
    __slots__ = ("channel_id", "type_name", "qos", "type_hash", "count")

    def __init__(self, channel_id: int, type_name: str, qos: str, type_hash: str) -> None:
        self.channel_id, self.type_name, self.qos, self.type_hash = (
            channel_id,
            type_name,
            qos,
            type_hash,
        )
        self.count = 0


class BagWriter:
    """Record CDR messages into one ``.mcap`` file that ROS 2 tools open as a bag.

    ``metadata`` holds the run parameters (nested maps allowed); they are flattened to
    string -> string and stored as rosbag2 ``custom_data`` and as the ``nh_run`` record.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        metadata: Mapping[str, object] | None = None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
        flush_every_s: float | None = None,
        ros_distro: str = "jazzy",
    ) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"compression {compression!r} not in {sorted(_COMPRESSION)}")
        if chunk_size <= 0:
            raise ValueError("chunk_size must be positive")
        if flush_every_s is not None and flush_every_s <= 0:
            raise ValueError("flush_every_s must be positive")
        path = Path(path)
        if path.suffix == ".mcap":
            self.bag_dir: Path | None = None
            self.path = path
        else:
            if path.exists() and (not path.is_dir() or any(path.iterdir())):
                raise FileExistsError(f"bag directory {path} already exists and is not empty")
            path.mkdir(parents=True, exist_ok=True)
            self.bag_dir = path
            self.path = path / storage_file_name(path)
        self._run = flatten_run_metadata(metadata or {})
        self._ros_distro = ros_distro
        self._flush_every = flush_every_s
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._start: int | None = None
        self._end: int | None = None
        self._closed = False
        self._written = 0
        self._flushed = 0
        self._sink = _UnbufferedFile(self.path)
        self._mcap = McapWriter(
            self._sink,  # type: ignore[arg-type]
            chunk_size=chunk_size,
            compression=_COMPRESSION[compression],
            index_types=IndexType.ALL,
            repeat_channels=True,
            repeat_schemas=True,
            use_chunking=True,
            use_statistics=True,
            use_summary_offsets=True,
            enable_crcs=True,
            enable_data_crcs=True,
        )
        self._mcap.start(profile="ros2", library=LIBRARY)
        self._mcap.add_metadata(RECORD_NAME, {RECORD_KEY: self._serialized_metadata()})
        self._mcap.add_metadata(RUN_RECORD_NAME, self._run)
        self._last_flush = time.monotonic()
        self._write_metadata_yaml()

    def add_topic(
        self,
        topic: str,
        type_name: str,
        message_definition: str,
        offered_qos_profiles: str | None = None,
        type_hash: str = "",
    ) -> int:
        """Declare a topic; returns its channel id.

        ``offered_qos_profiles`` is rosbag2's YAML list string (see ``qos.qos_profiles_yaml``;
        default: reliable, volatile, keep-last 10); ``type_hash`` is ``RIHS01_<64 hex>``.
        """
        self._check_open()
        if not topic.startswith("/") or topic in self._topics:
            raise ValueError(f"topic {topic!r} must be absolute and not yet added")
        if not _TYPE_NAME.match(type_name):
            raise ValueError(f"type name {type_name!r} is not pkg/msg/Type (or srv/action)")
        if not _TYPE_HASH.match(type_hash):
            raise ValueError(f"type hash {type_hash!r} is not RIHS01_<64 lowercase hex>")
        qos = qos_profiles_yaml() if offered_qos_profiles is None else offered_qos_profiles
        parse_offered_qos_profiles(qos)
        schema_id = self._schemas.get(type_name)
        if schema_id is None:
            schema_id = self._mcap.register_schema(
                name=type_name, encoding="ros2msg", data=message_definition.encode()
            )
            self._schemas[type_name] = schema_id
        channel_id = self._mcap.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={"offered_qos_profiles": qos, "topic_type_hash": type_hash},
        )
        self._topics[topic] = _Topic(channel_id, type_name, qos, type_hash)
        return channel_id

    def set_offered_qos_profiles(self, topic: str, offered_qos_profiles: str) -> None:
        """Replace a topic's offered profiles in the bag metadata (``rosbag2`` record at
        close, ``metadata.yaml``), e.g. when a publisher joined after ``add_topic``; the
        channel record keeps the profiles offered when the topic was added."""
        self._check_open()
        parse_offered_qos_profiles(offered_qos_profiles)
        self._topics[topic].qos = offered_qos_profiles

    def add_topic_from_typestore(
        self,
        topic: str,
        type_name: str,
        typestore: object,
        *,
        offered_qos_profiles: str | None = None,
        sources: Mapping[str, str] | None = None,
    ) -> int:
        """``add_topic`` with the schema text and RIHS01 hash taken from a rosbags typestore."""
        text = message_definition_text(type_name, typestore, sources)
        type_hash = typestore.hash_rihs01(type_name)  # type: ignore[attr-defined]
        return self.add_topic(topic, type_name, text, offered_qos_profiles, type_hash)

    def write(
        self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int | None = None
    ) -> None:
        """Append one CDR message (``data`` starts with the 4-byte encapsulation header)."""
        entry = self._topics.get(topic)
        if entry is None or self._closed:
            self._check_open()
            raise KeyError(f"topic {topic!r} was not added")
        if len(data) < 4 or data[0] != 0:
            raise ValueError(f"{topic}: payload does not start with a CDR encapsulation header")
        if log_time_ns < 0:
            raise ValueError(f"{topic}: negative log time {log_time_ns}")
        entry.count += 1
        self._written += 1
        self._mcap.add_message(
            channel_id=entry.channel_id,
            log_time=log_time_ns,
            data=data,
            publish_time=log_time_ns if publish_time_ns is None else publish_time_ns,
            sequence=entry.count & 0xFFFFFFFF,
        )
        if self._start is None or log_time_ns < self._start:
            self._start = log_time_ns
        if self._end is None or log_time_ns > self._end:
            self._end = log_time_ns
        if self._flush_every is not None:
            now = time.monotonic()
            if now - self._last_flush >= self._flush_every:
                self._mcap.flush()
                self._last_flush, self._flushed = now, self._written
                self._write_metadata_yaml()

    def flush(self) -> None:
        """Close the open chunk now (its messages are on disk when this returns)."""
        self._check_open()
        self._mcap.flush()
        self._last_flush, self._flushed = time.monotonic(), self._written
        self._write_metadata_yaml()

    @property
    def flushed_messages(self) -> int:
        """Messages known to be in the file (a lower bound: full chunks also close)."""
        return self._flushed

    def message_counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return {name: t.count for name, t in self._topics.items()}

    def close(self) -> None:
        """Write the last chunk, the final rosbag2 metadata, the summary and the footer."""
        if self._closed:
            return
        self._closed = True
        try:
            self._mcap.flush()
            self._mcap.add_metadata(RECORD_NAME, {RECORD_KEY: self._serialized_metadata()})
            self._mcap.finish()
        finally:
            self._sink.close()
        self._write_metadata_yaml()

    def _serialized_metadata(self) -> str:
        return serialize_bag_metadata(self._metadata_node())

    def _write_metadata_yaml(self) -> None:
        """``metadata.yaml`` of a bag directory, replaced atomically (nothing for a file)."""
        if self.bag_dir is None:
            return
        tmp = self.bag_dir / f".{METADATA_FILE}.tmp"
        tmp.write_text(metadata_yaml(self._metadata_node()))
        os.replace(tmp, self.bag_dir / METADATA_FILE)

    def _metadata_node(self) -> dict[str, object]:
        topics = [
            TopicEntry(name, t.type_name, t.qos, t.type_hash, t.count)
            for name, t in self._topics.items()
        ]
        node = build_bag_metadata(
            file_name=self.path.name,
            topics=topics,
            start_ns=self._start,
            end_ns=self._end,
            custom_data=self._run,
            ros_distro=self._ros_distro,
        )
        return node

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"bag {self.path} is closed")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
