"""QoS: explicit mapping to Cyclone DDS and the behaviour ROS users rely on."""

from __future__ import annotations

import time

import pytest
from cyclonedds.qos import Policy
from nh_dds_runtime.qos import (
    MAX_BLOCKING_TIME_NS,
    InvalidQoSProfileException,
    as_profile,
    dds_qos,
)
from nh_dds_runtime.seam import (
    DurabilityPolicy,
    HistoryPolicy,
    Node,
    QoSProfile,
    ReliabilityPolicy,
    import_message,
    qos_profile_sensor_data,
)
from runtime_helpers import spin_until

Int = import_message("std_msgs/msg/Int64")


def test_int_depth_means_ros_default_profile() -> None:
    p = as_profile(10)
    assert (p.history, p.depth, p.reliability, p.durability) == (
        HistoryPolicy.KEEP_LAST, 10, ReliabilityPolicy.RELIABLE, DurabilityPolicy.VOLATILE)
    with pytest.raises(InvalidQoSProfileException, match="depth"):
        QoSProfile(reliability=ReliabilityPolicy.RELIABLE)


def test_mapping_is_explicit() -> None:
    q = dds_qos(QoSProfile(depth=7), user_data=b"typehash=RIHS01_x;", writer=True)
    assert q[Policy.History] == Policy.History.KeepLast(depth=7)
    assert q[Policy.Reliability] == Policy.Reliability.Reliable(
        max_blocking_time=MAX_BLOCKING_TIME_NS)
    assert q[Policy.Durability] == Policy.Durability.Volatile
    assert q[Policy.DataRepresentation] == Policy.DataRepresentation(
        use_cdrv0_representation=True)  # XCDR1 only, like both Jazzy DDS rmws
    assert q[Policy.WriterDataLifecycle] == Policy.WriterDataLifecycle(autodispose=False)
    assert q[Policy.Userdata] == Policy.Userdata(data=b"typehash=RIHS01_x;")
    sensor = dds_qos(qos_profile_sensor_data, user_data=b"", writer=False)
    assert sensor[Policy.Reliability] == Policy.Reliability.BestEffort
    assert sensor[Policy.History] == Policy.History.KeepLast(depth=5)
    latched = dds_qos(QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL),
                      user_data=b"", writer=True)
    assert latched[Policy.Durability] == Policy.Durability.TransientLocal
    assert latched[Policy.DurabilityService].history == Policy.History.KeepLast(depth=1)
    keep_all = dds_qos(QoSProfile(history=HistoryPolicy.KEEP_ALL), user_data=b"", writer=True)
    assert keep_all[Policy.History] == Policy.History.KeepAll


def _collector(node, topic: str, qos) -> list[int]:
    got: list[int] = []
    node.create_subscription(Int, topic, lambda m: got.append(m.data), qos)
    return got


def test_reliability_compatibility(ros) -> None:
    node = Node("qos_rel")
    best_effort_pub = node.create_publisher(Int, "/be", qos_profile_sensor_data)
    reliable_sub = _collector(node, "/be", QoSProfile(depth=10))
    reliable_pub = node.create_publisher(Int, "/rel", QoSProfile(depth=10))
    best_effort_sub = _collector(node, "/rel", qos_profile_sensor_data)
    assert spin_until(ros, node, lambda: reliable_pub.get_subscription_count() == 1, 5)
    for i in range(3):
        best_effort_pub.publish(Int(data=i))
        reliable_pub.publish(Int(data=i))
    assert spin_until(ros, node, lambda: len(best_effort_sub) == 3, 5)
    assert best_effort_sub == [0, 1, 2]
    # a reliable reader does not match a best-effort writer (RxO), so it hears nothing
    assert best_effort_pub.get_subscription_count() == 0 and reliable_sub == []


def test_transient_local_late_joiner_gets_last_sample(ros) -> None:
    node = Node("qos_latch")
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    pub = node.create_publisher(Int, "/latched", latched)
    for i in range(3):
        pub.publish(Int(data=i))
    late = _collector(node, "/latched", latched)
    late_volatile = _collector(node, "/latched", QoSProfile(depth=10))
    assert spin_until(ros, node, lambda: late == [2], 5)
    spin_until(ros, node, lambda: False, 0.3)
    assert late == [2] and late_volatile == []


def test_keep_last_depth_is_honoured(ros) -> None:
    node = Node("qos_depth")
    pub = node.create_publisher(Int, "/burst", QoSProfile(depth=50))
    got = _collector(node, "/burst", QoSProfile(depth=3))
    assert spin_until(ros, node, lambda: pub.get_subscription_count() == 1, 5)
    for i in range(10):
        pub.publish(Int(data=i))
    time.sleep(0.3)  # not spinning: the reader's history keeps only the newest 3
    assert spin_until(ros, node, lambda: len(got) >= 3, 5)
    spin_until(ros, node, lambda: False, 0.2)
    assert got == [7, 8, 9]
