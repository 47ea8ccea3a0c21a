"""How many publishers each of a node's input topics has, against ``expected_publishers``.

:class:`PublisherWatch` is the nodes' defence against a second publisher on a topic
they act on (a rogue process, a second controller): counted, logged once per episode
with the publishers' names, listed in the summary and, with
``extra_publisher_policy: refuse``, a signal for the node to stop acting on its inputs.
The same on both backends (real rclpy and the runtime both count matched publishers).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any


class PublisherWatch:
    """How many publishers each input subscription has, against ``expected_publishers``.

    Twice a second (a wall timer) every subscription's matched publication count is
    read (``Subscription.get_publisher_count()``: real rclpy and the runtime both have
    it; only matched publishers can deliver data). More than expected on a topic --
    a rogue process publishing valid but conflicting states or commands -- is logged
    once per episode with the publishers' node names, counted, and listed in the
    summary; with ``extra_publisher_policy: refuse`` :attr:`refusing` is true while it
    lasts and the node stops acting on its inputs (what that means is the node's:
    zero effort or nothing published). Keeping such publishers out entirely is DDS
    Security's job (SROS2 enclaves with access control), not this watch's.
    """

    PERIOD = 0.5

    def __init__(self, node: Any, subscriptions: Sequence[Any], values: Mapping[str, Any]) -> None:
        self.node = node
        self.expected = int(values["expected_publishers"])
        self.refuse = values["extra_publisher_policy"] == "refuse"
        self.subscriptions = list(subscriptions) if self.expected > 0 else []
        self.topics: dict[str, dict[str, Any]] = {
            s.topic_name: {"expected": self.expected, "publishers": 0, "max_publishers": 0,
                           "extra_events": 0, "seen": []} for s in self.subscriptions}
        self.contested: set[str] = set()
        self.events = 0
        self.first_event_wall: float | None = None
        self.timer = node.create_timer(self.PERIOD, self.check) if self.subscriptions else None

    @property
    def refusing(self) -> bool:
        return self.refuse and bool(self.contested)

    def _names(self, topic: str) -> list[str]:
        try:
            infos = self.node.get_publishers_info_by_topic(topic)
        except Exception:  # noqa: BLE001 - graph queries are best effort
            return []
        names = []
        for info in infos:
            # The GID tells publishers apart where the node is unknown (a raw DDS writer;
            # the runtime does not resolve node names).
            try:
                gid = bytes(info.endpoint_gid).hex()
            except (TypeError, ValueError):
                gid = "?"
            node = info.node_name or ""
            known = node and "UNKNOWN" not in node
            label = f"{info.node_namespace.rstrip('/')}/{node}" if known else "unknown node"
            names.append(f"{label} (gid {gid})")
        return sorted(names)

    def check(self) -> None:
        for sub in self.subscriptions:
            topic = sub.topic_name
            entry = self.topics[topic]
            try:
                count = int(sub.get_publisher_count())
            except Exception:  # noqa: BLE001 - a subscription being destroyed
                continue
            changed = count != entry["publishers"]
            entry["publishers"] = count
            entry["max_publishers"] = max(entry["max_publishers"], count)
            if changed or topic in self.contested:  # node names may be discovered later
                entry["seen"] = sorted(set(entry["seen"]) | set(self._names(topic)))
            if count > self.expected and topic not in self.contested:
                self.contested.add(topic)
                entry["extra_events"] += 1
                self.events += 1
                if self.first_event_wall is None:
                    self.first_event_wall = time.time()
                what = ("refusing it (extra_publisher_policy: refuse)" if self.refuse
                        else "still using it (extra_publisher_policy: warn)")
                self.node.get_logger().warn(
                    f"{count} publishers on {topic}, expected {self.expected}: "
                    f"{', '.join(entry['seen']) or 'unknown nodes'}; {what}")
            elif count <= self.expected and topic in self.contested:
                self.contested.discard(topic)
                self.node.get_logger().info(
                    f"{topic}: {count} publisher(s) again"
                    + ("; using it again" if self.refuse else ""))

    def summary(self) -> dict[str, Any]:
        """For a node summary: per topic the counts and the publishers' node names seen."""
        return {"expected_publishers": self.expected,
                "extra_publisher_events": self.events,
                "extra_publisher_first_wall": self.first_event_wall,
                "publishers": {t: dict(e) for t, e in self.topics.items()}}
