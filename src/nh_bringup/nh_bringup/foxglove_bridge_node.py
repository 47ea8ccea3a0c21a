"""Live view: every graph topic over the Foxglove WebSocket protocol (foxglove-sdk).

Foxglove and Lichtblick connect to ``ws://127.0.0.1:<port>`` ("Open connection" ->
"Foxglove WebSocket") and see the graph's topics with the same ``ros2msg`` schemas as
the bag (``topic_schemas``) and the raw CDR of each message, which they decode
themselves: nothing is deserialized here. Like ros-foxglove-bridge, a ROS topic is
subscribed only while some client subscribes to its channel, best effort (a slow viewer
never pushes back on the control loop). ``max_rate`` (Hz) samples each topic: its
subscriptions keep the latest message only (keep last 1) and belong to a second node
that no executor waits on; a timer at ``max_rate`` takes what arrived and serves it, so
a 500 Hz graph costs the bridge ``max_rate`` wake-ups a second, not one per message
(DDS's receive thread still stores each sample, in C). ``max_rate`` 0 serves every
message as it comes (keep last 10). The server listens on ``address`` (127.0.0.1:
nothing leaves the host unless asked, e.g. ``-p address:=0.0.0.0``).

``./nh run nh_bringup foxglove_bridge`` beside a running graph, or ``./nh graph --live``.
The layout ``src/nh_bringup/foxglove/nh_stabilization_layout.json`` (Foxglove: Layouts
-> Import) shows rho, efforts, tracking error and the robot's pose from ``odom``, live and
for a recorded bag alike.
"""

from __future__ import annotations

import threading
import time

from nh_dds_runtime.seam import (
    BACKEND,
    HistoryPolicy,
    Node,
    QoSProfile,
    ReliabilityPolicy,
    SingleThreadedExecutor,
    import_message,
)
from nh_kinematics.graph_topics import GRAPH_TOPICS
from nh_node_tools.node_tools import (
    ParameterError,
    declare_from_schema,
    run_node,
    write_node_summary,
)
from nh_node_tools.process_stats import ActiveCpu, process_stats

from nh_bringup.topic_schemas import definition_source

#: How often (s) the node applies the clients' subscribe / unsubscribe requests.
RECONCILE_PERIOD_S = 0.1


class _Listener:
    """foxglove-sdk's ServerListener: runs on the SDK's thread, so it only records which
    channels have subscribers; the node's timer acts on it in the executor."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.subscribers: dict[int, set[int]] = {}  # channel id -> client ids
        self.clients_seen: set[int] = set()

    def on_subscribe(self, client, channel) -> None:
        with self.lock:
            self.subscribers.setdefault(channel.id, set()).add(client.id)
            self.clients_seen.add(client.id)

    def on_unsubscribe(self, client, channel) -> None:
        with self.lock:
            self.subscribers.get(channel.id, set()).discard(client.id)

    def wanted(self) -> set[int]:
        with self.lock:
            return {cid for cid, clients in self.subscribers.items() if clients}


class _Topic:
    def __init__(self, name: str, fqn: str, type_name: str, channel) -> None:
        self.name, self.fqn, self.type_name, self.channel = name, fqn, type_name, channel
        self.subscription = None
        self.sent = 0
        self.received = 0


class FoxgloveBridgeNode(Node):
    def __init__(self) -> None:
        super().__init__("foxglove_bridge")
        self.done = False
        self.exit_code = 0
        p = declare_from_schema(self, "foxglove_bridge")  # foxglove_bridge_parameters.yaml
        self.summary_file = p["summary_file"]
        self.max_rate = float(p["max_rate"])
        try:
            import foxglove
            from foxglove import Channel, Context, Schema
        except ImportError as exc:
            raise ParameterError(f"the live view needs foxglove-sdk (pip install "
                                 f"foxglove-sdk): {exc}") from None
        self._fox = Context()
        definitions = definition_source(BACKEND)
        self.topics: dict[int, _Topic] = {}
        for name, type_name in GRAPH_TOPICS.items():
            fqn = self.resolve_topic_name(name)
            text, _ = definitions(type_name)
            channel = Channel(fqn, schema=Schema(name=type_name, encoding="ros2msg",
                                                 data=text.encode()),
                              message_encoding="cdr", context=self._fox)
            self.topics[channel.id()] = _Topic(name, fqn, type_name, channel)
        self._listener = _Listener()
        self.active = ActiveCpu()  # CPU from the first frame served to the last (steady state)
        try:
            self.server = foxglove.start_server(
                name=f"nh_stabilization {self.get_namespace()}", host=p["address"],
                port=int(p["port"]), server_listener=self._listener, context=self._fox,
                supported_encodings=["cdr"])
        except Exception as exc:  # noqa: BLE001 - e.g. the port is taken: one line
            raise ParameterError(f"parameter 'port': cannot serve on {p['address']}:"
                                 f"{p['port']}: {exc}") from None
        self.port = self.server.port
        self.create_timer(RECONCILE_PERIOD_S, self._reconcile)
        # Sampled mode: the subscriptions live on a node that only _sample() spins.
        self._sampler = self._sampler_exec = None
        if self.max_rate > 0:
            self._sampler = Node("foxglove_bridge_sampler", namespace=self.get_namespace())
            self._sampler_exec = SingleThreadedExecutor()
            self._sampler_exec.add_node(self._sampler)
            self.create_timer(1.0 / self.max_rate, self._sample)
        self.get_logger().info(
            f"foxglove_bridge: {len(self.topics)} topics on ws://{p['address']}:{self.port} "
            "(Foxglove / Lichtblick: Open connection -> Foxglove WebSocket)")

    def _reconcile(self) -> None:
        """Subscribe the topics some client wants, drop the others."""
        wanted = self._listener.wanted()
        owner = self._sampler or self
        for cid, topic in self.topics.items():
            if cid in wanted and topic.subscription is None:
                qos = QoSProfile(depth=1 if self._sampler else 10,
                                 history=HistoryPolicy.KEEP_LAST,
                                 reliability=ReliabilityPolicy.BEST_EFFORT)
                topic.subscription = owner.create_subscription(
                    import_message(topic.type_name), topic.fqn, self._callback(topic), qos,
                    raw=True)
            elif cid not in wanted and topic.subscription is not None:
                owner.destroy_subscription(topic.subscription)
                topic.subscription = None

    def _sample(self) -> None:
        """Serve the latest message of each subscribed topic (at most one each)."""
        for _ in range(sum(t.subscription is not None for t in self.topics.values())):
            self._sampler_exec.spin_once(timeout_sec=0.0)

    def _callback(self, topic: _Topic):
        log = topic.channel.log
        mark = self.active.mark

        def on_message(data: bytes) -> None:
            topic.received += 1
            log(bytes(data), log_time=time.time_ns())
            mark()  # the CPU window: first frame served to last
            topic.sent += 1

        return on_message

    def on_shutdown(self) -> None:
        self.server.stop()
        if self._sampler is not None:
            self._sampler_exec.shutdown()
            self._sampler.destroy_node()
        summary = {"node": "foxglove_bridge", "port": self.port,
                   "clients": len(self._listener.clients_seen),
                   "received": {t.fqn: t.received for t in self.topics.values()},
                   "sent": {t.fqn: t.sent for t in self.topics.values()},
                   **process_stats(self.active)}
        write_node_summary(self, self.summary_file, summary)  # atomic


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(FoxgloveBridgeNode, "foxglove_bridge", args))


if __name__ == "__main__":
    main()
