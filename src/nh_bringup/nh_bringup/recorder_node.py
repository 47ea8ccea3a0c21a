"""Recorder node: every graph topic into one rosbag2-format MCAP file.

Subscribes to the graph's topics as serialized CDR (``raw=True``, nothing is
deserialized) with reliable, keep-all QoS, so a slow disk pushes back on the
publishers instead of losing samples, and writes them with
:class:`nh_bringup.bag.BagWriter` (chunked, zstd, summary, indexes, the
``rosbag2`` metadata record). ``log_time`` is the receive time, as in
rosbag2. The run's parameters (``metadata_file``, YAML) are stored in the
file. Chunks are closed at least every ``flush_every`` seconds, so a killed
run leaves a file readable up to the last chunk.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import yaml
from nh_dds_runtime.interfaces import definition_text, typestore
from nh_dds_runtime.node_tools import ParameterError, declare, process_stats, run_node
from nh_dds_runtime.seam import HistoryPolicy, Node, QoSProfile, import_message

from nh_bringup.bag.message_definition import message_definition_text
from nh_bringup.bag.qos import qos_profiles_yaml
from nh_bringup.bag.writer import BagWriter

# Topic -> type of every topic the graph publishes.
GRAPH_TOPICS = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/odom": "nav_msgs/msg/Odometry",
    "/desired_velocity": "nh_msgs/msg/ReducedVelocityStamped",
    "/effort_controller/commands": "std_msgs/msg/Float64MultiArray",
    "/adaptive_tracker/diagnostics": "nh_msgs/msg/TrackerDiagnostics",
}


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


class RecorderNode(Node):
    def __init__(self) -> None:
        super().__init__("recorder")
        self.done = False
        self.exit_code = 0
        bag_path = declare(self, "bag_path", "run.mcap", lambda a: a.endswith(".mcap"),
                           "a path ending in .mcap")
        flush_every = declare(self, "flush_every", 1.0, lambda a: a > 0, "> 0")
        metadata_file = declare(self, "metadata_file", "")
        self.summary_file = declare(self, "summary_file", "")
        metadata: dict = {"software_version": software_version()}
        if metadata_file:
            try:
                metadata.update(yaml.safe_load(Path(metadata_file).read_text()) or {})
            except (OSError, yaml.YAMLError) as exc:
                raise ParameterError(f"parameter 'metadata_file': {exc}") from None
        self.writer = BagWriter(bag_path, metadata=metadata, flush_every_s=flush_every)
        for type_name in GRAPH_TOPICS.values():
            import_message(type_name)  # registers project types in the typestore
        store = typestore()
        # Keep-all + reliable: a reader that cannot keep up slows the writer down
        # rather than dropping samples (the depth bounds nothing under KEEP_ALL).
        qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_ALL)
        offered = qos_profiles_yaml("reliable", "volatile", "keep_last", 100)
        self.counts: dict[str, int] = {}
        for topic, type_name in GRAPH_TOPICS.items():
            schema = message_definition_text(type_name, store, definition_text)
            self.writer.add_topic(topic, type_name, schema, offered, store.hash_rihs01(type_name))
            self.counts[topic] = 0
            msg_type = import_message(type_name)
            self.create_subscription(msg_type, topic, self._callback(topic), qos, raw=True)
        self.bag_path = bag_path
        self.get_logger().info(f"recorder: {len(GRAPH_TOPICS)} topics -> {bag_path}")

    def _callback(self, topic: str):
        write = self.writer.write
        counts = self.counts

        def on_message(data: bytes) -> None:
            write(topic, bytes(data), time.time_ns())
            counts[topic] += 1

        return on_message

    def on_shutdown(self) -> None:
        self.writer.close()
        total = sum(self.counts.values())
        summary = {"node": "recorder", "bag": self.bag_path, "recorded": total,
                   "per_topic": dict(self.counts), **process_stats()}
        if self.summary_file:
            Path(self.summary_file).write_text(json.dumps(summary, indent=2))
        self.get_logger().info(f"recorder: {total} messages -> {self.bag_path}")


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_node(RecorderNode, "recorder", args))


if __name__ == "__main__":
    main()
