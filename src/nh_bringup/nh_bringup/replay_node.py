"""Replay node: republishes a recorded bag onto the graph, so a node can be re-run on it.

    python -m nh_bringup.replay_node --ros-args -p bag:=runs/<run>/bag [-p rate:=1.0]
        [-p topics:="[/clock, /joint_states, /odom]"] [-p flow_topic:=/desired_velocity]

The recorded CDR bytes are published as they are (``publisher.publish(raw)``),
nothing is re-encoded.  By default only the plant's topics are replayed
(``/clock``, ``/joint_states``, ``/odom``): start a stabilizer or tracker node
with the bag's parameters and it computes on the recorded states.

Parameters:

- ``bag``: a rosbag2 bag directory, a run directory or an ``.mcap`` file (a damaged
  one is replayed as far as readable; the damage is logged).
- ``rate``: 1.0 = recorded speed, 2.0 = twice as fast, 0.0 = as fast as possible
  (write a float: rclpy refuses an integer for a double parameter).
- ``topics``: topics to replay (their types come from the bag).
- ``order``: ``stamp`` (default) publishes in the publishers' order on the
  header-stamp timeline (``nh_analysis.timeline``: the recorder's
  receive order can interleave topics in bursts, which would make a consumer
  that pairs states by stamp drop some); ``log`` uses the receive order and
  times, like ``ros2 bag play``.
- ``publish_clock``: when ``/clock`` is not among the replayed recorded
  topics, publish ``rosgraph_msgs/Clock`` from the replay timeline at
  ``clock_frequency`` Hz of bag time.
- ``wait_for_subscribers``: start only when every replayed topic (but
  ``/clock``) has this many subscribers (and ``flow_topic``, if set, has a
  publisher), then wait ``startup_delay`` s; give up after ``wait_timeout`` s.
- ``flow_topic`` / ``flow_after`` / ``flow_window`` / ``flow_timeout``: flow
  control.  Each message published on ``flow_after`` (default ``/odom``, the
  second half of a state) expects one answer on ``flow_topic`` (e.g.
  ``/desired_velocity``); at most ``flow_window`` may be unanswered, so a
  consumer with a finite queue loses nothing even at ``rate:=0``.  An answer
  missing for ``flow_timeout`` s is logged and skipped.
- ``depth``: publisher history depth (reliable, volatile, keep-last).
- ``summary_file``: JSON summary written at shutdown.

Publishers are reliable.  The node exits (code 0) once everything is
published (and, with flow control, answered).
"""

from __future__ import annotations

import inspect
import time
from dataclasses import dataclass

from nh_analysis.timeline import message_stamp, publication_order, topic_ranks
from nh_bag.reader import BagDamage, BagError, open_bag
from nh_dds_runtime.seam import Duration, Node, QoSProfile, import_message
from nh_kinematics.ros_messages import NS_PER_S, set_stamp
from nh_node_tools.node_tools import (
    EXIT_RUNTIME_FAILURE,
    ParameterError,
    declare_from_schema,
    run_node,
    write_node_summary,
)

CLOCK_TOPIC = "/clock"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
TICK_S = 0.001  # pacing timer
BATCH = 2000  # messages per timer callback at most (keeps the executor responsive)


@dataclass(frozen=True)
class ReplayItem:
    """One message to publish: topic, CDR bytes and its time on the replay timeline (ns)."""

    topic: str
    data: bytes
    t_ns: int


@dataclass
class ReplayPlan:
    """Everything read from the bag."""

    items: list[ReplayItem]
    types: dict[str, str]
    damage: list[BagDamage]
    missing: list[str]


def load_plan(path: str, topics: list[str], order: str = "stamp") -> ReplayPlan:
    """Read the chosen topics of a bag in replay order (see the module docstring)."""
    with open_bag(path) as bag:
        info = bag.topics()
        chosen = [t for t in topics if t in info]
        types = {t: info[t].type_name for t in chosen}
        msgs = list(bag.messages(chosen))
        if order == "log":
            items = [ReplayItem(m.topic, m.data, m.log_time_ns) for m in msgs]
        else:
            stamps: list[int | None] = []
            for m in msgs:
                try:
                    stamps.append(message_stamp(bag.deserialize(m.data, m.type_name)))
                except Exception:  # noqa: BLE001 - unreadable payload: timed by its neighbours
                    stamps.append(None)
            keyed = publication_order(stamps, topic_ranks([m.topic for m in msgs]))
            items = []
            last = 0
            for i in keyed:
                s = stamps[i]
                last = s if s is not None else last
                items.append(ReplayItem(msgs[i].topic, msgs[i].data, last))
        return ReplayPlan(items, types, list(bag.damage), [t for t in topics if t not in info])


class ReplayNode(Node):
    """Publishes a bag's messages on their topics, paced and optionally flow-controlled."""

    def __init__(self) -> None:
        super().__init__("replay")
        self.done = False
        self.exit_code = 0
        p = declare_from_schema(self, "replay")  # replay_parameters.yaml
        path, self.rate, topics, order = p["bag"], p["rate"], p["topics"], p["order"]
        publish_clock, clock_hz = p["publish_clock"], p["clock_frequency"]
        self.wait_subs, self.wait_timeout = p["wait_for_subscribers"], p["wait_timeout"]
        self.startup_delay = p["startup_delay"]
        self.flow_topic, self.flow_after = p["flow_topic"], p["flow_after"]
        self.flow_window, self.flow_timeout = p["flow_window"], p["flow_timeout"]
        depth = p["depth"]
        self.summary_file = p["summary_file"]
        if self.flow_topic and self.flow_topic in topics:
            raise ParameterError(f"parameter 'flow_topic'={self.flow_topic!r} is also replayed: "
                                 "the replay would count its own messages as answers")
        try:
            plan = load_plan(path, list(topics), order)
        except (BagError, OSError) as exc:
            raise ParameterError(f"parameter 'bag': {exc}") from None
        log = self.get_logger()
        for d in plan.damage:
            log.warn(f"bag damage [{d.kind}]: {d.detail}")
        if plan.missing:
            log.warn(f"not in the bag, not replayed: {plan.missing}")
        if not plan.items:
            raise ParameterError(f"parameter 'bag': {path} holds no message on {list(topics)}")
        self.items = plan.items
        qos = QoSProfile(depth=depth)
        self.pubs = {t: self.create_publisher(import_message(ty), t, qos)
                     for t, ty in plan.types.items()}
        self.clock_pub = None
        self.clock_period_ns = int(NS_PER_S / clock_hz)
        if publish_clock and CLOCK_TOPIC not in self.pubs:
            self.Clock = import_message(CLOCK_TYPE)
            self.clock_pub = self.create_publisher(self.Clock, CLOCK_TOPIC, qos)
        if self.flow_topic:
            flow_type = plan.types.get(self.flow_topic) or self._recorded_type(path)
            self.create_subscription(import_message(flow_type), self.flow_topic, self.on_answer,
                                     QoSProfile(depth=depth), raw=True)
        self.published = {t: 0 for t in self.pubs}
        self.clock_published = 0
        self.last_clock_ns: int | None = None
        self.i = 0
        self.outstanding = 0
        self.answers = 0
        self.flow_timeouts = 0
        self.block_since = 0.0
        self.started = False
        self.ready_since: float | None = None
        self.created = time.monotonic()
        self.wall0_ns = 0
        self.t_first = self.items[0].t_ns
        self.finished_at: float | None = None
        self.create_timer(TICK_S, self.tick)
        log.info(f"replay: {len(self.items)} messages of {sorted(self.pubs)} from {path}, "
                 f"rate {self.rate:g}, order {order}"
                 + (f", flow control on {self.flow_topic}" if self.flow_topic else ""))

    def _recorded_type(self, path: str) -> str:
        with open_bag(path) as bag:
            info = bag.topics().get(self.flow_topic)
        if info is None:
            raise ParameterError(f"parameter 'flow_topic': {self.flow_topic} is not in the bag, "
                                 "so its type is unknown")
        return info.type_name

    # ------------------------------------------------------------------ start-up
    def _connected(self) -> bool:
        if self.wait_subs and any(p.get_subscription_count() < self.wait_subs
                                  for t, p in self.pubs.items() if t != CLOCK_TOPIC):
            return False
        return not self.flow_topic or self.count_publishers(self.flow_topic) >= 1

    def tick(self) -> None:
        now = time.monotonic()
        if self.done:
            return
        if not self.started:
            if not self._connected():
                self.ready_since = None
                if now - self.created > self.wait_timeout:
                    self.get_logger().error(
                        f"replay: subscribers/flow publisher not matched within "
                        f"{self.wait_timeout} s; giving up")
                    self.exit_code = EXIT_RUNTIME_FAILURE
                    self.done = True
                return
            self.ready_since = self.ready_since or now
            if now - self.ready_since < self.startup_delay:
                return
            self.started = True
            self.wall0_ns = time.monotonic_ns()
            self.block_since = now
            self.get_logger().info("replay: starting")
        self.pump()

    # ------------------------------------------------------------------ publishing
    def on_answer(self, _data: bytes) -> None:
        self.answers += 1
        self.outstanding = max(0, self.outstanding - 1)
        self.block_since = time.monotonic()
        if self.started and not self.done:
            self.pump()

    def _flow_blocked(self) -> bool:
        if not self.flow_topic or self.outstanding < self.flow_window:
            return False
        if time.monotonic() - self.block_since <= self.flow_timeout:
            return True
        self.flow_timeouts += 1
        self.get_logger().warn(f"replay: no answer on {self.flow_topic} for "
                               f"{self.flow_timeout} s; continuing")
        self.outstanding = 0
        self.block_since = time.monotonic()
        return False

    def _publish_clock(self, t_ns: int) -> None:
        if self.last_clock_ns is not None and t_ns - self.last_clock_ns < self.clock_period_ns:
            return
        msg = self.Clock()
        set_stamp(msg.clock, t_ns)
        self.clock_pub.publish(msg)
        self.clock_published += 1
        self.last_clock_ns = t_ns

    def pump(self) -> None:
        """Publish every message that is due and allowed by the flow window."""
        budget = BATCH
        while self.i < len(self.items) and budget > 0:
            if self._flow_blocked():
                return
            item = self.items[self.i]
            if self.rate > 0:
                due = self.wall0_ns + (item.t_ns - self.t_first) / self.rate
                if due > time.monotonic_ns():
                    return
            if self.clock_pub is not None:
                self._publish_clock(item.t_ns)
            self.pubs[item.topic].publish(item.data)
            self.published[item.topic] += 1
            self.i += 1
            budget -= 1
            if self.flow_topic and item.topic == self.flow_after:
                self.outstanding += 1
                self.block_since = time.monotonic()
        if self.i < len(self.items):
            return
        if self.flow_topic and self.outstanding:
            if time.monotonic() - self.block_since <= self.flow_timeout:
                return  # the last answers are still due
            self.flow_timeouts += 1
        self._finish()

    def _finish(self) -> None:
        if self.finished_at is None:
            self.finished_at = time.monotonic()
            for pub in [*self.pubs.values(), self.clock_pub]:
                if pub is not None:
                    _wait_acked(pub, 2.0)
            self.get_logger().info(f"replay: done, {sum(self.published.values())} messages "
                                   f"published")
        self.done = True

    def summary(self) -> dict:
        wall = ((self.finished_at or time.monotonic()) - self.wall0_ns / 1e9
                if self.started else 0.0)
        return {"node": "replay", "messages": len(self.items), "published": dict(self.published),
                "published_total": sum(self.published.values()),
                "clock_synthesized": self.clock_published, "answers": self.answers,
                "flow_timeouts": self.flow_timeouts, "completed": self.i == len(self.items),
                "wall_time_s": wall}

    def on_shutdown(self) -> None:
        write_node_summary(self, self.summary_file, self.summary())  # atomic


def _wait_acked(pub: object, seconds: float) -> None:
    """Let reliable readers acknowledge everything before the writer goes (both backends)."""
    wait = getattr(pub, "wait_for_all_acked", None)
    if wait is None:
        return
    try:
        params = inspect.signature(wait).parameters
        if "timeout_sec" in params:
            wait(timeout_sec=seconds)
        elif "timeout" in params:
            wait(timeout=Duration(seconds=seconds))
    except Exception:  # noqa: BLE001 - best effort before exiting
        pass


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(ReplayNode, "replay", args))


if __name__ == "__main__":
    main()
