"""Network confinement, domain ids, and ROS 2 wire/graph conventions seen from DDS."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest
from cyclonedds.builtin import (
    BuiltinDataReader,
    BuiltinTopicDcpsParticipant,
    BuiltinTopicDcpsPublication,
)
from cyclonedds.core import InstanceState
from cyclonedds.domain import DomainParticipant
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from nh_dds_runtime.context import Context
from nh_dds_runtime.interfaces import import_message, type_hash
from nh_dds_runtime.network import NetworkConfigError, domain_id_from_env, plan_network
from nh_dds_runtime.seam import DurabilityPolicy, Node, QoSProfile
from runtime_helpers import spin_until

JointState = import_message("sensor_msgs/msg/JointState")


def test_default_config_is_loopback_only() -> None:
    plan = plan_network({})
    assert plan.mode == "localhost" and plan.loopback_only
    root = ET.fromstring(plan.config_xml)
    interfaces = root.findall(".//Interfaces/NetworkInterface")
    assert [i.attrib for i in interfaces] == [{"name": "lo"}]
    assert root.find(".//AllowMulticast").text == "false"
    assert [p.attrib["address"] for p in root.findall(".//Peers/Peer")] == ["127.0.0.1"]
    addresses = [e.attrib.get("address") for e in root.iter() if "address" in e.attrib]
    assert addresses == ["127.0.0.1"]  # no other host or interface anywhere


def test_config_selection() -> None:
    assert plan_network({"CYCLONEDDS_URI": "file:///x.xml"}).config_xml is None
    assert plan_network({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}).mode == "subnet"
    assert plan_network({"NH_DDS_NETWORK": "subnet"}).config_xml is None
    assert "eth0" in plan_network({"NH_DDS_NETWORK": "eth0"}).config_xml
    off = plan_network({"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"})
    assert "ros_discovery_off_" in off.config_xml
    peers = plan_network({"ROS_STATIC_PEERS": "10.0.0.5"})
    assert "10.0.0.5" in peers.config_xml and "name='lo'" in peers.config_xml
    with pytest.raises(NetworkConfigError, match="ROS_AUTOMATIC_DISCOVERY_RANGE='LAN'"):
        plan_network({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LAN"})


@pytest.mark.parametrize("env", [
    {}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"},
    {"NH_DDS_NETWORK": "lo"}])
def test_every_built_config_bounds_the_sample_size(env: dict) -> None:
    """Cyclone drops a sample larger than MaxSampleSize before reassembling or delivering
    it; an option Cyclone did not know would make domain creation fail."""
    from cyclonedds.domain import Domain
    from nh_dds_runtime.network import MAX_SAMPLE_SIZE

    xml = plan_network(env).config_xml
    size = ET.fromstring(xml).find(".//Internal/MaxSampleSize").text
    assert size == f"{MAX_SAMPLE_SIZE}B" and MAX_SAMPLE_SIZE == 1 << 20
    Domain(231, xml)  # accepted by this Cyclone (11.0.1)


def test_loopback_sockets_are_pinned_to_lo() -> None:
    """Cyclone binds its receive sockets to 0.0.0.0; the runtime restricts them to lo
    (tests/reliability/test_network_exposure.py sends from another network namespace)."""
    import socket

    from nh_dds_runtime.network import pin_sockets_to_loopback, udp_socket_fds

    before = udp_socket_fds()
    wild, local = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(
        socket.AF_INET, socket.SOCK_DGRAM)
    try:
        wild.bind(("0.0.0.0", 0))
        local.bind(("127.0.0.1", 0))
        pinned, errors = pin_sockets_to_loopback(udp_socket_fds() - before)
        assert (pinned, errors) == (1, [])
        assert wild.getsockopt(socket.SOL_SOCKET, socket.SO_BINDTODEVICE, 16).rstrip(
            b"\0") == b"lo"
        assert local.getsockopt(socket.SOL_SOCKET, socket.SO_BINDTODEVICE, 16).rstrip(
            b"\0") == b""
    finally:
        wild.close()
        local.close()


@pytest.mark.parametrize(("value", "needle"), [
    ("abc", "ROS_DOMAIN_ID='abc' is not an integer; expected 0..232"),
    ("300", "ROS_DOMAIN_ID=300 is out of range; expected 0..232"),
    ("-1", "ROS_DOMAIN_ID=-1 is out of range"),
])
def test_bad_domain_id(value: str, needle: str, monkeypatch) -> None:
    assert domain_id_from_env(env={"ROS_DOMAIN_ID": "17"}) == 17
    with pytest.raises(NetworkConfigError) as err:
        domain_id_from_env(env={"ROS_DOMAIN_ID": value})
    assert needle in str(err.value)
    monkeypatch.setenv("ROS_DOMAIN_ID", value)
    with pytest.raises(NetworkConfigError, match="ROS_DOMAIN_ID"):
        Context().init([])


def test_domains_do_not_see_each_other(domain_id) -> None:
    other_id = domain_id + 1 if domain_id < 232 else domain_id - 1
    a, b, c = Context(), Context(), Context()
    a.init([], domain_id=domain_id)
    b.init([], domain_id=domain_id)
    c.init([], domain_id=other_id)
    try:
        pub = Node("pub", context=a).create_publisher(JointState, "/shared", 10)
        same = Node("same", context=b)
        other = Node("other", context=c)
        heard_same: list = []
        heard_other: list = []
        same.create_subscription(JointState, "/shared", heard_same.append, 10)
        other.create_subscription(JointState, "/shared", heard_other.append, 10)
        from nh_dds_runtime.executor import SingleThreadedExecutor

        ex_b, ex_c = SingleThreadedExecutor(context=b), SingleThreadedExecutor(context=c)
        ex_b.add_node(same)
        ex_c.add_node(other)
        import time

        end = time.monotonic() + 5
        while time.monotonic() < end and not heard_same:
            pub.publish(JointState(name=["x"]))
            ex_b.spin_once(timeout_sec=0.05)
            ex_c.spin_once(timeout_sec=0)
        for _ in range(10):
            ex_c.spin_once(timeout_sec=0.02)
        assert heard_same and heard_same[0].name == ["x"]
        assert heard_other == []
        assert other.count_publishers("/shared") == 0
        assert same.count_publishers("/shared") == 1
    finally:
        for ctx in (a, b, c):
            ctx.try_shutdown()


def _alive(samples):
    return [s for s in samples if s.sample_info.instance_state == InstanceState.Alive]


def test_ros2_wire_conventions_and_discovery_info(ros, domain_id) -> None:
    node = Node("wire_talker", namespace="/robot")
    pub = node.create_publisher(JointState, "/joint_states", 10)
    sub = node.create_subscription(JointState, "~/cmd", lambda m: None, 10)
    raw: list[bytes] = []
    node.create_subscription(JointState, "/joint_states", raw.append, 10, raw=True)
    assert sub.topic_name == "/robot/wire_talker/cmd"

    observer = DomainParticipant(domain_id)
    pubs = BuiltinDataReader(observer, BuiltinTopicDcpsPublication)
    parts = BuiltinDataReader(observer, BuiltinTopicDcpsParticipant)
    pei_type = import_message("rmw_dds_common/msg/ParticipantEntitiesInfo")
    topic = Topic(observer, "ros_discovery_info", pei_type)
    info_reader = DataReader(observer, topic, qos=Qos(
        Policy.Reliability.Reliable(max_blocking_time=10**8),
        Policy.Durability.TransientLocal, Policy.History.KeepLast(1)))

    def endpoints():
        return {e.topic_name: e for e in _alive(pubs.read(N=1000))}

    assert spin_until(ros, node, lambda: "rt/joint_states" in endpoints(), 5)
    ep = endpoints()["rt/joint_states"]
    assert ep.type_name == "sensor_msgs::msg::dds_::JointState_"
    assert ep.qos[Policy.Userdata].data == f"typehash={type_hash(JointState)};".encode()
    assert ep.qos[Policy.Reliability] == Policy.Reliability.Reliable(max_blocking_time=10**8)
    ours = [p for p in _alive(parts.read(N=100))
            if p.key.bytes == node.context.session.graph.participant_gid]
    assert ours and ours[0].qos[Policy.Userdata].data == b"enclave=/;"

    pub.publish(JointState(name=["j"], position=[1.0]))
    assert spin_until(ros, node, lambda: raw, 5)
    assert raw[0][:4] == b"\x00\x01\x00\x00" and JointState.deserialize(raw[0]).name == ["j"]

    def announced():
        samples = [s for s in info_reader.read(N=10) if hasattr(s, "gid")]
        return samples[-1] if samples else None

    assert spin_until(ros, node, lambda: announced() is not None, 5)
    info = announced()
    assert bytes(info.gid.data) == observer_visible_gid(node)
    entry = next(n for n in info.node_entities_info_seq if n.node_name == "wire_talker")
    assert entry.node_namespace == "/robot"
    assert pub._gid in [bytes(g.data) for g in entry.writer_gid_seq]
    assert sub._gid in [bytes(g.data) for g in entry.reader_gid_seq]
    assert len(pub._gid) == 16  # rmw_dds_common/Gid is char[16] since Iron
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert latched.durability == DurabilityPolicy.TRANSIENT_LOCAL


def observer_visible_gid(node) -> bytes:
    return node.context.session.participant.guid.bytes
