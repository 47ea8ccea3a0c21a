"""/rosout: node loggers (and their children) publish rcl_interfaces/msg/Log with rcl's
QoS; other loggers stay on the console."""

from __future__ import annotations

from nh_dds_runtime.interfaces import import_message
from nh_dds_runtime.logger import get_logger
from nh_dds_runtime.qos import DurabilityPolicy
from nh_dds_runtime.rosout import ROSOUT_QOS
from nh_dds_runtime.seam import Node
from runtime_helpers import spin_until

LOG = "rcl_interfaces/msg/Log"


def test_node_log_lines_on_rosout(ros) -> None:
    node = Node("talkative", namespace="/robot")
    node.get_logger().info("before anyone listens")  # transient-local: still delivered
    lines = []
    listener = Node("rosout_listener", enable_rosout=False)
    listener.create_subscription(import_message(LOG), "/rosout", lines.append, ROSOUT_QOS)
    node.get_logger().warn("a warning")
    node.get_logger().get_child("part").error("from a child")
    node.get_logger().debug("below the level: not emitted, not published")
    get_logger("no_node_has_this").info("console only")
    assert spin_until(ros, listener, lambda: len(lines) >= 3)
    mine = [(m.name, m.level, m.msg) for m in lines]
    assert mine == [("robot.talkative", 20, "before anyone listens"),
                    ("robot.talkative", 30, "a warning"),
                    ("robot.talkative.part", 40, "from a child")]
    first = lines[0]
    assert first.function == "test_node_log_lines_on_rosout" and first.file == __file__
    assert first.line > 0 and first.stamp.sec > 0


def test_rosout_qos_is_rcls(ros) -> None:
    assert ROSOUT_QOS.depth == 1000 and ROSOUT_QOS.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert ROSOUT_QOS.lifespan.nanoseconds == 10 * 10**9
    node = Node("counted")
    assert [p.topic_name for p in node.publishers] == ["/rosout", "/parameter_events"]
    node.destroy_node()
    get_logger("counted").info("after destroy: console only, nothing raised")
