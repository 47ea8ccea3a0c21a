"""rosbag2's ``offered_qos_profiles`` YAML (rosbag2_storage ``qos.cpp``, Jazzy).

Metadata version 9 writes policies as rmw strings (``rmw_qos_*_policy_to_str``:
``keep_last``, ``reliable``, ``transient_local``, ``automatic``, ...; ``unknown`` for
UNKNOWN); versions 4-8 wrote the rmw enum integers.  Durations are ``{sec, nsec}``; the
default here is what a discovered endpoint reports for "unspecified", RMW_DURATION_INFINITE
``{sec: 9223372036, nsec: 854775807}``, as seen in bags recorded by ``ros2 bag record``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import yaml

from .yaml_block import dump

METADATA_VERSION = 9
INFINITE: tuple[int, int] = (9223372036, 854775807)

# rmw enum values (rmw/types.h); v9 writes the names, v8 the numbers.
HISTORY = {"system_default": 0, "keep_last": 1, "keep_all": 2, "unknown": 3}
RELIABILITY = {
    "system_default": 0,
    "reliable": 1,
    "best_effort": 2,
    "unknown": 3,
    "best_available": 4,
}
DURABILITY = {
    "system_default": 0,
    "transient_local": 1,
    "volatile": 2,
    "unknown": 3,
    "best_available": 4,
}
LIVELINESS = {
    "system_default": 0,
    "automatic": 1,
    "manual_by_topic": 3,
    "unknown": 4,
    "best_available": 5,
}


def _policy(table: dict[str, int], value: str, what: str, version: int) -> str | int:
    if value not in table:
        raise ValueError(f"{what} {value!r} is not one of {sorted(table)}")
    return value if version >= 9 else table[value]


def _duration(value: tuple[int, int]) -> dict[str, int]:
    sec, nsec = value
    if not (0 <= nsec < 1_000_000_000) or sec < 0:
        raise ValueError(f"duration {value!r} is not (sec >= 0, 0 <= nsec < 1e9)")
    return {"sec": int(sec), "nsec": int(nsec)}


@dataclass(frozen=True)
class QosProfile:
    """One offered QoS profile (rmw_qos_profile_t fields, rmw string names)."""

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_last"
    depth: int = 10
    deadline: tuple[int, int] = INFINITE
    lifespan: tuple[int, int] = INFINITE
    liveliness: str = "automatic"
    liveliness_lease_duration: tuple[int, int] = INFINITE
    avoid_ros_namespace_conventions: bool = False

    def to_node(self, version: int = METADATA_VERSION) -> dict[str, object]:
        """The profile as rosbag2 encodes it, keys in rosbag2's order."""
        if self.depth < 0:
            raise ValueError(f"depth {self.depth} < 0")
        return {
            "history": _policy(HISTORY, self.history, "history", version),
            "depth": int(self.depth),
            "reliability": _policy(RELIABILITY, self.reliability, "reliability", version),
            "durability": _policy(DURABILITY, self.durability, "durability", version),
            "deadline": _duration(self.deadline),
            "lifespan": _duration(self.lifespan),
            "liveliness": _policy(LIVELINESS, self.liveliness, "liveliness", version),
            "liveliness_lease_duration": _duration(self.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(self.avoid_ros_namespace_conventions),
        }


def offered_qos_profiles_yaml(
    profiles: Sequence[QosProfile], version: int = METADATA_VERSION
) -> str:
    """The channel-metadata string (``serialize_rclcpp_qos_vector``): a YAML list."""
    if not 4 <= version <= METADATA_VERSION:
        raise ValueError(f"QoS serialization version {version} not in 4..{METADATA_VERSION}")
    return dump([p.to_node(version) for p in profiles])


def qos_profiles_yaml(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
    depth: int = 10,
    *,
    version: int = METADATA_VERSION,
) -> str:
    """A one-publisher ``offered_qos_profiles`` string from the four policies that matter."""
    profile = QosProfile(
        reliability=reliability, durability=durability, history=history, depth=depth
    )
    return offered_qos_profiles_yaml([profile], version)


def parse_offered_qos_profiles(text: str) -> list[dict[str, object]]:
    """Parse an ``offered_qos_profiles`` string; raises ValueError unless a list of maps."""
    if text.strip() == "":
        return []
    try:
        node = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"offered_qos_profiles is not YAML: {exc}") from None
    if not isinstance(node, list) or not all(isinstance(p, dict) for p in node):
        raise ValueError("offered_qos_profiles is not a YAML list of profiles")
    return node
