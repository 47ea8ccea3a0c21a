"""Recorder node: every graph topic into one rosbag2 bag directory, as ``ros2 bag record``.

What it does the way rosbag2's recorder does (rosbag2_transport ``recorder.cpp``,
rosbag2_storage ``qos.cpp``, Jazzy):

- **Discovery first.** A topic is subscribed once a publisher of it is discovered (polled
  every 50 ms), with the QoS *adapted to the offers*: reliable only if every
  publisher offers reliable, transient_local only if every one offers it
  (``Rosbag2QoS::adapt_request_to_offers``). So a best_effort graph is recorded, and
  a reliable one loses nothing (keep-all: a slow disk pushes back on the publishers).
- **The offers are stored**: each topic's ``offered_qos_profiles`` (channel metadata,
  ``metadata.yaml``) are the profiles its publishers offered, as discovered.
- **Times**: ``log_time`` is the reception time, ``publish_time`` the publisher's source
  timestamp (DDS SampleInfo, rclpy ``MessageInfo['source_timestamp']``).
- **Type hash** from the discovered endpoint (``topic_type_hash``); **schemas** from the
  installed ``.msg`` files (ament index ``share/<pkg>/msg``) on real rclpy, as rosbag2's
  LocalMessageDefinitionSource reads them; on the project's runtime from its interfaces.

Per publisher: each message is counted under its writer's GUID (``per_publisher``; the
runtime's MessageInfo carries ``publisher_gid``, rclpy's has none: ``unknown``), so the
graph runner's check compares each node's own count with its own writers' messages and
lists any other writer. Each message is also decoded as a subscriber would (the backend's
deserializer); one that does not decode (valid CDR, bad UTF-8) is still written as received
-- rosbag2 records raw bytes too -- but counted (``undecodable``) and warned about once.

Beyond rosbag2: a publisher that joins later and that the subscription cannot match
(it offers best_effort while the recorder requested reliable, or volatile against
transient_local) makes the recorder subscribe again with the QoS adapted to all offers
(rosbag2 warns and loses that publisher); both subscriptions overlap for a second and a
message seen on both is written once. The plant's state topics are subscribed last,
once the controllers' topics are (at most ``HOLD_S`` later), so that a lockstep graph,
whose plant starts when its state topics have their subscribers, is recorded from its
first message.

Names are the graph's relative ones (``graph_topics``): ``__ns:=/robot1`` records
``/robot1/joint_states`` etc. The bag (``bag_path``, a directory unless it ends in
``.mcap``) is written by :class:`nh_bag.BagWriter`; chunks are closed at least
every ``flush_every`` seconds, so a killed run leaves a bag readable up to the last chunk.
A write that fails (disk full: ENOSPC, quota, file-size limit) stops the recording with one
ERROR line and exit code ``EXIT_DISK_FULL`` (4; other write errors 3): the bag stays
readable up to its last complete chunk and the graph runner stops the graph naming the
cause. The summary is written atomically (``nh_node_tools.files``).
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import yaml
from nh_bag.qos import INFINITE, QosProfile, offered_qos_profiles_yaml
from nh_bag.writer import BagWriter
from nh_dds_runtime.seam import (
    BACKEND,
    DurabilityPolicy,
    HistoryPolicy,
    Node,
    QoSProfile,
    ReliabilityPolicy,
    import_message,
)
from nh_kinematics.graph_topics import GRAPH_TOPICS
from nh_node_tools.files import EXIT_DISK_FULL, describe_os_error, is_disk_full
from nh_node_tools.node_tools import (
    EXIT_RUNTIME_FAILURE,
    ParameterError,
    declare_from_schema,
    run_node,
    write_node_summary,
)
from nh_node_tools.process_stats import process_stats

from nh_bringup.topic_schemas import definition_source

__all__ = ["GRAPH_TOPICS", "RecorderNode", "adapt_request_to_offers", "main"]

DISCOVERY_PERIOD_S = 0.05
#: After HOLD_S the graph is up: new publishers are looked for this often (rosbag2: 0.1 s).
SLOW_DISCOVERY_PERIOD_S = 0.5
#: The plant's state topics wait at most this long for the controllers' topics.
HOLD_S = 10.0
STATE_TOPICS = ("joint_states", "odom")
CONTROLLER_TOPICS = ("desired_velocity", "effort_controller/commands")
#: Seconds an old and a new subscription of one topic overlap (duplicates dropped).
OVERLAP_S = 1.0
_HASH = re.compile(r"^RIHS01_[0-9a-f]{64}$")
_INFINITE_NS = INFINITE[0] * 1_000_000_000 + INFINITE[1]


def software_version() -> str:
    """The project version (package.xml) and git commit when available."""
    import subprocess

    root = Path(__file__).resolve().parents[3]
    version = "0.1.0"
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        commit = ""
    return f"{version}+{commit}" if commit else version


def _policy(value: object) -> str:
    """An rclpy / runtime QoS enum as rmw's string (``ReliabilityPolicy.BEST_EFFORT`` ->
    ``best_effort``)."""
    return getattr(value, "name", str(value)).lower()


def _duration(value: object) -> tuple[int, int]:
    ns = int(getattr(value, "nanoseconds", 0))
    ns = min(max(ns, 0), _INFINITE_NS)
    return divmod(ns, 1_000_000_000)  # type: ignore[return-value]


def offered_profile(qos: object) -> QosProfile:
    """An endpoint's QoS (rclpy's or the runtime's QoSProfile) as rosbag2 stores it."""
    return QosProfile(
        reliability=_policy(qos.reliability),  # type: ignore[attr-defined]
        durability=_policy(qos.durability),  # type: ignore[attr-defined]
        history=_policy(qos.history),  # type: ignore[attr-defined]
        depth=int(qos.depth),  # type: ignore[attr-defined]
        deadline=_duration(qos.deadline),  # type: ignore[attr-defined]
        lifespan=_duration(qos.lifespan),  # type: ignore[attr-defined]
        liveliness=_policy(qos.liveliness),  # type: ignore[attr-defined]
        liveliness_lease_duration=_duration(qos.liveliness_lease_duration),  # type: ignore[attr-defined]
        avoid_ros_namespace_conventions=bool(qos.avoid_ros_namespace_conventions),  # type: ignore[attr-defined]
    )


def adapt_request_to_offers(offers: list[QosProfile]) -> tuple[str, str]:
    """rosbag2's rule: (reliability, durability) a subscription requests so that it
    matches every offer: reliable / transient_local only if all offer it."""
    reliable = bool(offers) and all(p.reliability == "reliable" for p in offers)
    latched = bool(offers) and all(p.durability == "transient_local" for p in offers)
    return ("reliable" if reliable else "best_effort",
            "transient_local" if latched else "volatile")


class _Topic:
    """One recorded topic: its subscription(s), the offers seen, the overlap filter."""

    def __init__(self, name: str, fqn: str, type_name: str) -> None:
        self.name, self.fqn, self.type_name = name, fqn, type_name
        self.subscription = None
        self.request: tuple[str, str] | None = None
        self.offers: dict[bytes, QosProfile] = {}  # publisher gid -> offered profile
        self.retiring: list[tuple[object, float]] = []  # (old subscription, drop at)
        self.seen: set[tuple[int, bytes]] | None = None  # overlap: messages written
        self.count = 0
        self.duplicates = 0
        self.resubscribed = 0
        self.per_publisher: dict[str, int] = {}  # writer GUID (hex) or "unknown" -> written
        self.undecodable = 0  # written as received (as rosbag2), but not decodable
        self.first_undecodable = ""


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        self.done = False
        self.exit_code = 0
        p = declare_from_schema(self, "recorder")  # recorder_parameters.yaml
        bag_path, flush_every = p["bag_path"], p["flush_every"]
        metadata_file = p["metadata_file"]
        self.summary_file = p["summary_file"]
        metadata: dict = {"software_version": software_version()}
        if metadata_file:
            try:
                metadata.update(yaml.safe_load(Path(metadata_file).read_text()) or {})
            except (OSError, yaml.YAMLError) as exc:
                raise ParameterError(f"parameter 'metadata_file': {exc}") from None
        try:
            self.writer = BagWriter(bag_path, metadata=metadata, flush_every_s=flush_every)
        except FileExistsError as exc:
            raise ParameterError(f"parameter 'bag_path': {exc}") from None
        self.bag_path = str(self.writer.bag_dir or self.writer.path)
        self._definitions = definition_source(BACKEND)
        self.topics = {name: _Topic(name, self.resolve_topic_name(name), type_name)
                       for name, type_name in GRAPH_TOPICS.items()}
        self._started = time.monotonic()
        self.write_error: str | None = None  # set when a write failed: recording stopped
        self._timer = self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        self.get_logger().info(f"recorder: {len(self.topics)} topics -> {self.bag_path}")

    # ------------------------------------------------------------------ discovery
    def _discover(self) -> None:
        now = time.monotonic()
        if self._timer.timer_period_ns < SLOW_DISCOVERY_PERIOD_S * 1e9 and (
                now - self._started > HOLD_S):
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(SLOW_DISCOVERY_PERIOD_S, self._discover)
        controllers_in = all(self.topics[t].subscription is not None for t in CONTROLLER_TOPICS)
        hold = not controllers_in and now - self._started < HOLD_S
        for topic in self.topics.values():
            for sub, drop_at in list(topic.retiring):
                if now >= drop_at:
                    self.destroy_subscription(sub)
                    topic.retiring.remove((sub, drop_at))
                    if not topic.retiring:
                        topic.seen = None
            if topic.subscription is None and hold and topic.name in STATE_TOPICS:
                continue
            infos = self.get_publishers_info_by_topic(topic.fqn)
            new = {bytes(i.endpoint_gid): i for i in infos
                   if bytes(i.endpoint_gid) not in topic.offers}
            if not new:
                continue
            for gid, info in new.items():
                topic.offers[gid] = offered_profile(info.qos_profile)
            offers = list(topic.offers.values())
            try:
                if topic.subscription is None:
                    hash_ = str(next(iter(new.values())).topic_type_hash)
                    self._add_topic(topic, hash_)
                else:
                    self.writer.set_offered_qos_profiles(topic.fqn,
                                                         offered_qos_profiles_yaml(offers))
                    self._adapt(topic)
            except OSError as exc:
                self._stop_writing(exc)
                return

    def _add_topic(self, topic: _Topic, type_hash: str) -> None:
        text, own_hash = self._definitions(topic.type_name)
        offered = offered_qos_profiles_yaml(list(topic.offers.values()))
        self.writer.add_topic(topic.fqn, topic.type_name, text, offered,
                              type_hash if _HASH.match(type_hash) else own_hash)
        self._subscribe(topic)

    def _adapt(self, topic: _Topic) -> None:
        """Subscribe again if the current request cannot match every offer."""
        wanted = adapt_request_to_offers(list(topic.offers.values()))
        if wanted == topic.request:
            return
        rel_ok = topic.request[0] == "best_effort" or wanted[0] == "reliable"
        dur_ok = topic.request[1] == "volatile" or wanted[1] == "transient_local"
        if rel_ok and dur_ok:
            return  # still matches everyone (rosbag2 keeps it too)
        self.get_logger().warn(
            f"recorder: a new publisher on {topic.fqn} offers {wanted[0]}/{wanted[1]} where "
            f"{topic.request[0]}/{topic.request[1]} was requested: subscribing again with "
            f"{wanted[0]}/{wanted[1]}")
        topic.retiring.append((topic.subscription, time.monotonic() + OVERLAP_S))
        topic.seen = set()
        topic.resubscribed += 1
        self._subscribe(topic)

    def _subscribe(self, topic: _Topic) -> None:
        reliability, durability = adapt_request_to_offers(list(topic.offers.values()))
        topic.request = (reliability, durability)
        # Keep-all: a reader that cannot keep up slows a reliable writer down rather than
        # dropping samples (the depth bounds nothing under KEEP_ALL).
        qos = QoSProfile(
            depth=1000, history=HistoryPolicy.KEEP_ALL,
            reliability=(ReliabilityPolicy.RELIABLE if reliability == "reliable"
                         else ReliabilityPolicy.BEST_EFFORT),
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if durability == "transient_local"
                        else DurabilityPolicy.VOLATILE))
        topic.subscription = self.create_subscription(
            import_message(topic.type_name), topic.name, self._callback(topic), qos, raw=True)

    def _callback(self, topic: _Topic):
        write = self.writer.write
        fqn = topic.fqn
        decode = _decoder(import_message(topic.type_name))
        per_publisher = topic.per_publisher

        def on_message(data: bytes, info) -> None:
            if self.write_error is not None:
                return
            received = int(info.get("received_timestamp") or 0) or time.time_ns()
            source = int(info.get("source_timestamp") or 0) or received
            data = bytes(data)
            if topic.seen is not None:  # two subscriptions overlap: write each message once
                key = (source, data)
                if key in topic.seen:
                    topic.duplicates += 1
                    return
                topic.seen.add(key)
            try:
                write(fqn, data, received, source)
            except OSError as exc:
                self._stop_writing(exc)
                return
            topic.count += 1
            gid = info.get("publisher_gid")
            key = bytes(gid).hex() if gid else "unknown"
            per_publisher[key] = per_publisher.get(key, 0) + 1
            try:
                decode(data)
            except Exception as exc:  # noqa: BLE001 - any sample the decoder refuses
                topic.undecodable += 1
                if not topic.first_undecodable:
                    topic.first_undecodable = f"{type(exc).__name__}: {exc}"[:200]
                    self.get_logger().warn(
                        f"recorder: a {topic.type_name} sample on {fqn} does not decode "
                        f"({topic.first_undecodable}); recorded as received, as rosbag2 "
                        "does (counted in undecodable)")

        return on_message

    def _stop_writing(self, exc: OSError) -> None:
        """A write failed (disk full, ...): stop recording and end the node, once."""
        if self.write_error is not None:
            return
        self.write_error = f"{describe_os_error(exc)} writing {self.bag_path}"
        self.exit_code = EXIT_DISK_FULL if is_disk_full(exc) else EXIT_RUNTIME_FAILURE
        self.done = True
        self.get_logger().error(f"recorder: {self.write_error}: recording stopped; the bag "
                                "is readable up to its last complete chunk")

    def on_shutdown(self) -> None:
        try:
            self.writer.close()
        except OSError as exc:  # the footer did not fit: readable up to the last chunk
            self._stop_writing(exc)
        except Exception:  # noqa: BLE001 - after a failed write the writer may be broken
            if self.write_error is None:
                raise
        per_topic = {t.fqn: t.count for t in self.topics.values()}
        total = sum(per_topic.values())
        summary = {
            "node": "recorder", "bag": self.bag_path, "recorded": total, "per_topic": per_topic,
            "requested_qos": {t.fqn: "/".join(t.request) for t in self.topics.values()
                              if t.request is not None},
            "publishers_seen": {t.fqn: len(t.offers) for t in self.topics.values()},
            "resubscribed": {t.fqn: t.resubscribed for t in self.topics.values()
                             if t.resubscribed},
            "duplicates_dropped": sum(t.duplicates for t in self.topics.values()),
            "per_publisher": {t.fqn: dict(t.per_publisher) for t in self.topics.values()
                              if t.per_publisher},
            "undecodable": {t.fqn: t.undecodable for t in self.topics.values()
                            if t.undecodable},
            "write_error": self.write_error,
            **process_stats()}
        write_node_summary(self, self.summary_file, summary)
        self.get_logger().info(f"recorder: {total} messages -> {self.bag_path}")


def _decoder(msg_type: type):
    """bytes -> message with the backend's own deserializer (the runtime's generated codec,
    or rclpy's ``deserialize_message``): what a subscriber of the topic would do."""
    if BACKEND == "rclpy":
        from rclpy.serialization import deserialize_message

        return lambda data: deserialize_message(data, msg_type)
    return msg_type.deserialize


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(RecorderNode, "recorder", args))


if __name__ == "__main__":
    main()
