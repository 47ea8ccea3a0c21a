"""The ROS graph view of this process: ``ros_discovery_info`` and endpoint counts.

Jazzy's ``ros2 node list`` does not see DDS participants but nodes, which every rmw
announces on the DDS topic ``ros_discovery_info`` (no ``rt/`` prefix) as a
``rmw_dds_common::msg::dds_::ParticipantEntitiesInfo_`` sample: the participant GID
plus, per node, its namespace, name and the GIDs of its readers and writers.

GIDs are what rmw_cyclonedds (Jazzy) uses: the 16-byte DDS GUID of the entity, copied
verbatim into ``rmw_dds_common/msg/Gid`` (``char[16]`` since Iron; Humble had 24 bytes).
Publisher/subscriber counts come from Cyclone's built-in discovery topics, which
include endpoints of every vendor on the domain.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsPublication,
    BuiltinTopicDcpsSubscription,
)
from cyclonedds.core import InstanceState
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy

from .interfaces import import_message, type_hash
from .qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, dds_qos, profile_from_dds

__all__ = ["DISCOVERY_TOPIC", "GraphInfo", "NodeEntities", "TopicEndpointInfo", "gid_of"]

DISCOVERY_TOPIC = "ros_discovery_info"
DISCOVERY_TYPE = "rmw_dds_common/msg/ParticipantEntitiesInfo"


def gid_of(entity: Any) -> bytes:
    """The rmw GID of a Cyclone entity: its 16-byte GUID."""
    return entity.guid.bytes


@dataclass
class TopicEndpointInfo:
    """rclpy.topic_endpoint_info.TopicEndpointInfo (attributes only)."""

    node_name: str
    node_namespace: str
    topic_type: str
    topic_type_hash: str  # "RIHS01_<hex>" (rclpy: a TypeHash whose str() is that)
    endpoint_type: str
    endpoint_gid: bytes
    qos_profile: QoSProfile


@dataclass
class NodeEntities:
    namespace: str
    name: str
    reader_gids: list[bytes] = field(default_factory=list)
    writer_gids: list[bytes] = field(default_factory=list)


class GraphInfo:
    """Announces the nodes of one participant and answers graph queries."""

    def __init__(self, participant: Any, dds_publisher: Any, topic: Any) -> None:
        self._participant = participant
        self._gid = gid_of(participant)
        profile = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        user_data = f"typehash={type_hash(DISCOVERY_TYPE)};".encode()
        self._writer = DataWriter(
            dds_publisher, topic, qos=dds_qos(profile, user_data=user_data, writer=True)
        )
        self._readers: dict[str, tuple[BuiltinDataReader, dict]] = {}
        self._lock = threading.Lock()
        self._pei = import_message(DISCOVERY_TYPE)
        self._nei = import_message("rmw_dds_common/msg/NodeEntitiesInfo")
        self._gid_type = import_message("rmw_dds_common/msg/Gid")

    @property
    def participant_gid(self) -> bytes:
        return self._gid

    @property
    def writer(self) -> Any:
        return self._writer

    def message(self, nodes: Iterable[NodeEntities]) -> Any:
        gid = self._gid_type
        return self._pei(
            gid=gid(data=self._gid),
            node_entities_info_seq=[
                self._nei(
                    node_namespace=n.namespace,
                    node_name=n.name,
                    reader_gid_seq=[gid(data=g) for g in n.reader_gids],
                    writer_gid_seq=[gid(data=g) for g in n.writer_gids],
                )
                for n in nodes
            ],
        )

    def publish(self, nodes: Iterable[NodeEntities]) -> None:
        self._writer.write(self.message(nodes))

    def _endpoints(self, kind: str) -> dict[bytes, tuple[str, str, Any]]:
        """Alive endpoints of one kind, updated incrementally from the built-in topic."""
        with self._lock:
            entry = self._readers.get(kind)
            if entry is None:
                builtin = {"pub": BuiltinTopicDcpsPublication, "sub": BuiltinTopicDcpsSubscription}
                reader = BuiltinDataReader(self._participant, builtin[kind])
                entry = self._readers[kind] = (reader, {})
            reader, alive = entry
            while True:
                batch = reader.take(N=256)
                for s in batch:
                    info = s.sample_info
                    if info.valid_data and info.instance_state == InstanceState.Alive:
                        alive[s.key.bytes] = (s.topic_name, s.type_name, s.qos)
                    else:
                        alive.pop(s.key.bytes, None)
                if len(batch) < 256:
                    return alive

    def count(self, dds_topic: str, kind: str) -> int:
        """Alive DDS writers (``pub``) or readers (``sub``) on ``dds_topic``, any vendor."""
        return sum(1 for e in self._endpoints(kind).values() if e[0] == dds_topic)

    def endpoints_info(self, dds_topic: str, kind: str) -> list[TopicEndpointInfo]:
        """rclpy's ``get_publishers_info_by_topic`` / ``..._subscriptions_...`` for one DDS
        topic: type, type hash (from USER_DATA) and the QoS each endpoint offers or requests.
        Node names are not resolved (``_NODE_NAME_UNKNOWN_``, as rmw reports an endpoint
        whose node it has not seen)."""
        out = []
        for gid, (topic, type_name, qos) in sorted(self._endpoints(kind).items()):
            if topic != dds_topic:
                continue
            try:
                user_data = bytes(qos[Policy.Userdata].data).decode(errors="replace")
            except (KeyError, TypeError):
                user_data = ""
            match = re.search(r"typehash=(RIHS01_[0-9a-f]{64});", user_data)
            out.append(TopicEndpointInfo(
                node_name="_NODE_NAME_UNKNOWN_", node_namespace="_NODE_NAMESPACE_UNKNOWN_",
                topic_type=type_name.replace("::msg::dds_::", "/msg/").rstrip("_"),
                topic_type_hash=match[1] if match else "",
                endpoint_type="PUBLISHER" if kind == "pub" else "SUBSCRIPTION",
                endpoint_gid=gid, qos_profile=profile_from_dds(qos)))
        return out

    def topic_names_and_types(self) -> dict[str, set[str]]:
        """DDS topic name -> DDS type names seen on the domain."""
        out: dict[str, set[str]] = {}
        for kind in ("pub", "sub"):
            for topic, type_name, _ in list(self._endpoints(kind).values()):
                out.setdefault(topic, set()).add(type_name)
        return out
