"""``Node.get_publishers_info_by_topic`` (rclpy's API, what the recorder adapts its QoS to):
each publisher's offered QoS, type and type hash, as rmw_cyclonedds reports them."""

from __future__ import annotations

import time


def test_publishers_info_reports_each_offered_profile(ros) -> None:
    from nh_dds_runtime.seam import (
        DurabilityPolicy,
        HistoryPolicy,
        Node,
        QoSProfile,
        ReliabilityPolicy,
        import_message,
    )

    node = Node("endpoint_info", namespace="/robot1")
    string = import_message("std_msgs/msg/String")
    node.create_publisher(string, "chatter", QoSProfile(depth=7,
                                                         reliability=ReliabilityPolicy.BEST_EFFORT))
    node.create_publisher(string, "chatter", QoSProfile(
        depth=3, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    deadline = time.monotonic() + 10
    infos = []
    while len(infos) < 2 and time.monotonic() < deadline:
        infos = node.get_publishers_info_by_topic("chatter")
        time.sleep(0.05)
    assert infos == node.get_publishers_info_by_topic("/robot1/chatter")
    got = sorted((i.qos_profile.reliability, i.qos_profile.durability, i.qos_profile.history,
                  i.qos_profile.depth) for i in infos)
    assert got == sorted([
        (ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE, HistoryPolicy.KEEP_LAST, 7),
        (ReliabilityPolicy.RELIABLE, DurabilityPolicy.TRANSIENT_LOCAL, HistoryPolicy.KEEP_LAST, 3),
    ])
    for info in infos:
        assert info.topic_type == "std_msgs/msg/String"
        assert str(info.topic_type_hash).startswith("RIHS01_")
        assert info.endpoint_type == "PUBLISHER" and len(info.endpoint_gid) == 16
        # infinite deadline / lifespan / lease, as rmw reports an unset one
        assert info.qos_profile.deadline.nanoseconds == 2**63 - 1
    assert node.get_publishers_info_by_topic("nobody_publishes_this") == []
    node.destroy_node()
