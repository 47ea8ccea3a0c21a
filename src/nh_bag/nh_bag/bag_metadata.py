"""rosbag2 ``BagMetadata`` (version 9) as the MCAP plugin stores it, and our run parameters.

rosbag2_storage_mcap ``update_metadata`` writes a Metadata record named ``rosbag2`` whose
key ``serialized_metadata`` is ``YAML::Dump`` of the BagMetadata node itself: the same
fields as ``metadata.yaml`` but *without* the ``rosbag2_bagfile_information`` wrapper
(rosbag2_storage ``yaml.hpp`` ``convert<BagMetadata>::encode``; the plugin's
``read_metadata`` decodes the node directly).  Key order follows that encoder.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import yaml

from .qos import METADATA_VERSION, parse_offered_qos_profiles
from .yaml_block import dump

RECORD_NAME = "rosbag2"
RECORD_KEY = "serialized_metadata"
RUN_RECORD_NAME = "nh_run"
METADATA_FILE = "metadata.yaml"  # of a bag directory (rosbag2_storage metadata_io.cpp)
NO_MESSAGES_START = 2**63 - 1  # rosbag2's starting_time for an empty bag (time_point::max)
TOP_LEVEL_KEYS = (
    "version",
    "storage_identifier",
    "duration",
    "starting_time",
    "message_count",
    "topics_with_message_count",
    "compression_format",
    "compression_mode",
    "relative_file_paths",
    "files",
    "custom_data",
    "ros_distro",
)


@dataclass(frozen=True)
class TopicEntry:
    """One ``topics_with_message_count`` item."""

    name: str
    type: str
    offered_qos_profiles: str
    type_description_hash: str
    message_count: int
    serialization_format: str = "cdr"


def flatten_run_metadata(params: Mapping[str, object], prefix: str = "") -> dict[str, str]:
    """Run parameters as string -> string: nested maps become dotted keys, other values JSON.

    ``{"gains": {"k1": 2.0}, "system": "car"}`` -> ``{"gains.k1": "2.0", "system": "car"}``.
    """
    out: dict[str, str] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(flatten_run_metadata(value, name + "."))
        elif isinstance(value, str):
            out[name] = value
        else:
            out[name] = json.dumps(_plain(value), allow_nan=True)
    return out


def _plain(value: object) -> object:
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return value.tolist()  # type: ignore[union-attr]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, Sequence) and not isinstance(value, str | bytes):
        return [_plain(v) for v in value]
    return value


def build_bag_metadata(
    *,
    file_name: str,
    topics: Sequence[TopicEntry],
    start_ns: int | None,
    end_ns: int | None,
    custom_data: Mapping[str, str],
    ros_distro: str = "jazzy",
) -> dict[str, object]:
    """The BagMetadata node for a single-file MCAP bag (chunk compression is internal)."""
    count = sum(t.message_count for t in topics)
    start = NO_MESSAGES_START if start_ns is None else int(start_ns)
    duration = 0 if start_ns is None or end_ns is None else int(end_ns) - int(start_ns)
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": parse_offered_qos_profiles(t.offered_qos_profiles),
                    "type_description_hash": t.type_description_hash,
                },
                "message_count": t.message_count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": dict(sorted(custom_data.items())) or None,
        "ros_distro": ros_distro,
    }


def serialize_bag_metadata(node: Mapping[str, object]) -> str:
    """``YAML::Dump`` layout of the node (what goes under ``serialized_metadata``)."""
    return dump(node)


def metadata_yaml(node: Mapping[str, object]) -> str:
    """A bag directory's ``metadata.yaml``: the node under ``rosbag2_bagfile_information``
    (``MetadataIo::write_metadata``)."""
    return dump({"rosbag2_bagfile_information": dict(node)})


def parse_bag_metadata(text: str) -> dict[str, object]:
    """Parse ``serialized_metadata``; raises ValueError if it is not a v4+ BagMetadata map."""
    try:
        node = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"serialized_metadata is not YAML: {exc}") from None
    if isinstance(node, dict) and "rosbag2_bagfile_information" in node:
        node = node["rosbag2_bagfile_information"]  # metadata.yaml form
    if not isinstance(node, dict):
        raise ValueError("serialized_metadata is not a YAML map")
    missing = [k for k in TOP_LEVEL_KEYS if k not in node]
    version = node.get("version")
    if not isinstance(version, int):
        raise ValueError("serialized_metadata has no integer version")
    if version >= 9 and missing:
        raise ValueError(f"serialized_metadata (version {version}) lacks keys {missing}")
    return node
