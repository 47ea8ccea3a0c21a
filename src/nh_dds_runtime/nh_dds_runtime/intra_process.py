"""Intra-process delivery: a composed node's samples reach its neighbours without DDS.

rclcpp's component containers pass a message from a publisher to a subscription in the
same process directly (``use_intra_process_comms``); rclpy has no such path. This
runtime has one per context (:attr:`Context.use_intra_process_comms`, which the
container sets before it makes its nodes): a publisher hands each sample's serialized
bytes to the queues of the subscriptions of its own context on its topic, and the
executor runs them from there. Why not DDS's own local delivery (measured on the
composed lockstep graph, 2026-12-18): the executor's wait-set rounds, the take of each
reader and Cyclone's delivery were ~16 % of a step (py-spy); without them composed
lockstep runs 1.12x faster (median of interleaved pairs against ``--no-intra-process``)
and the executor's part of a step falls from ~75 to ~40 us.

Why the bytes and not the message object: rclpy code refills one message object and
publishes it again (the plant does, every step), so a subscriber still queued would
read the next sample through a shared object; and every subscriber gets its own
object, as over DDS. Each subscriber still decodes; a composed graph is therefore the
same graph bit for bit as the one over DDS.

Which pairs: a *writer* whose durability is volatile and which offers no deadline,
lifespan or finite liveliness lease (every topic of the control loop) is intra-process.
Its DDS writer ignores the readers of its own participant (``IgnoreLocal.Participant``,
so no sample arrives twice) and it hands each sample to every local subscription on its
DDS topic whose requested QoS it satisfies -- DDS's request/offer rules for what is
left: a reliable reader needs a reliable writer; a transient-local reader, a deadline
or a finite lease are not offered, so those readers get nothing, as over DDS. Other
writers (transient-local ones: ``/rosout``, latched topics) reach local readers over
DDS as before. The DDS write is always made: remote readers (a recorder in another
process, ``ros2 topic echo``) get every sample; with no remote reader Cyclone drops it
at once (~1 us here).

Depth: a subscription keeps its intra-process samples in a queue of its history depth
(KEEP_LAST n keeps the newest n, as its DDS reader would), so a slow subscriber skips
stale samples exactly as over DDS.
"""

from __future__ import annotations

import threading
from typing import Any, NamedTuple

from .qos import DurabilityPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["IntraProcess", "IntraSampleInfo", "accepts", "offers_intra_process"]

_INFINITE_NS = 2**63 - 1


class IntraSampleInfo(NamedTuple):
    """What a subscription needs of a sample's DDS SampleInfo (``source_timestamp``) plus
    the writer's GUID, which DDS would give through the publication handle."""

    source_timestamp: int
    publisher_gid: bytes
    publication_handle: None = None


def _unset(duration: Any) -> bool:
    """A QoS duration that asks for nothing: unspecified (0) or infinite."""
    ns = getattr(duration, "nanoseconds", 0)
    return ns <= 0 or ns >= _INFINITE_NS


def offers_intra_process(profile: QoSProfile) -> bool:
    """A publisher with this profile delivers to its own context's subscriptions itself:
    volatile, and nothing DDS must keep time for (deadline, lifespan, liveliness lease)."""
    return (profile.durability in (DurabilityPolicy.VOLATILE, DurabilityPolicy.SYSTEM_DEFAULT)
            and _unset(profile.deadline) and _unset(profile.lifespan)
            and profile.liveliness != LivelinessPolicy.MANUAL_BY_TOPIC
            and _unset(profile.liveliness_lease_duration))


def accepts(writer: QoSProfile, reader: QoSProfile) -> bool:
    """DDS's request/offer match of a reader against an intra-process writer (which
    offers volatile durability, automatic liveliness, no deadline and no lease)."""
    if reader.reliability == ReliabilityPolicy.RELIABLE and (
            writer.reliability == ReliabilityPolicy.BEST_EFFORT):
        return False
    return (reader.durability in (DurabilityPolicy.VOLATILE, DurabilityPolicy.SYSTEM_DEFAULT,
                                  DurabilityPolicy.BEST_AVAILABLE)
            and _unset(reader.deadline)
            and reader.liveliness != LivelinessPolicy.MANUAL_BY_TOPIC
            and _unset(reader.liveliness_lease_duration))


class IntraProcess:
    """The intra-process publishers and subscriptions of one DDS session, by DDS topic.

    ``version`` counts changes: a publisher keeps its list of targets until it moves.
    """

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._publishers: dict[str, list[Any]] = {}
        self._subscriptions: dict[str, list[Any]] = {}
        self.version = 0

    def add(self, dds_topic: str, endpoint: Any, publisher: bool) -> None:
        table = self._publishers if publisher else self._subscriptions
        with self._lock:
            table.setdefault(dds_topic, []).append(endpoint)
            self.version += 1

    def remove(self, dds_topic: str, endpoint: Any, publisher: bool) -> None:
        table = self._publishers if publisher else self._subscriptions
        with self._lock:
            entries = table.get(dds_topic, [])
            if endpoint in entries:
                entries.remove(endpoint)
                self.version += 1

    def targets(self, dds_topic: str, writer: QoSProfile) -> tuple[Any, ...]:
        """The subscriptions an intra-process publisher with ``writer`` QoS delivers to."""
        with self._lock:
            subs = list(self._subscriptions.get(dds_topic, ()))
        return tuple(s for s in subs if accepts(writer, s.qos_profile))

    def publisher_count(self, dds_topic: str, reader: QoSProfile) -> int:
        """How many intra-process publishers deliver to a subscription with ``reader``."""
        with self._lock:
            pubs = list(self._publishers.get(dds_topic, ()))
        return sum(accepts(p.qos_profile, reader) for p in pubs)
