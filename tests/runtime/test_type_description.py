"""RIHS01 hashes and type descriptions without ROS: Jazzy's values (from rosidl's
<Type>.json files of a real install; tests/interop compares every announced type)."""

from __future__ import annotations

from nh_dds_runtime.graph_info import DISCOVERY_TYPE
from nh_dds_runtime.interfaces import type_hash
from nh_dds_runtime.seam import Node
from nh_dds_runtime.type_description import FIELD_TYPE_IDS, type_description, type_sources

JAZZY = {
    "rmw_dds_common/msg/ParticipantEntitiesInfo":
        "RIHS01_91a0593bacdcc50ea9bdcf849a938b128412cc1ea821245c663bcd26f83c295e",
    "rcl_interfaces/msg/Log":
        "RIHS01_e28ce254ca8abc06abf92773b74602cdbf116ed34fbaf294fb9f81da9f318eac",
    "rcl_interfaces/srv/GetParameters":
        "RIHS01_bf9803d5c74cf989a5de3e0c2e99444599a627c7ff75f97b8c05b01003675cbc",
    "std_msgs/msg/Empty":
        "RIHS01_20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312",
    "service_msgs/msg/ServiceEventInfo":
        "RIHS01_41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45",
}


def test_jazzy_hashes() -> None:
    assert {name: type_hash(name) for name in JAZZY} == JAZZY


def test_char_is_uint8_as_rosidl_makes_it() -> None:
    assert FIELD_TYPE_IDS["char"] == FIELD_TYPE_IDS["uint8"] == 3
    gid = type_description("rmw_dds_common/msg/Gid")["type_description"]
    assert gid["fields"][0]["type"] == {"type_id": 48 + 3, "capacity": 16,
                                        "string_capacity": 0, "nested_type_name": ""}


def test_service_description_layout() -> None:
    root = type_description("rcl_interfaces/srv/GetParameters")
    assert [f["name"] for f in root["type_description"]["fields"]] == [
        "request_message", "response_message", "event_message"]
    names = [d["type_name"] for d in root["referenced_type_descriptions"]]
    assert names == sorted(names) and "rcl_interfaces/srv/GetParameters_Event" in names
    sources = dict((t, e) for t, e, _ in type_sources("rcl_interfaces/srv/GetParameters"))
    assert sources["rcl_interfaces/srv/GetParameters"] == "srv"
    assert sources["rcl_interfaces/srv/GetParameters_Request"] == "implicit"
    assert sources["rcl_interfaces/msg/ParameterValue"] == "msg"


def test_discovery_writer_announces_rosidls_hash(ros) -> None:
    node = Node("hashed")
    user_data = node.context.session.graph.writer.get_qos()
    text = bytes(next(p for p in user_data if type(p).__name__ == "Userdata").data).decode()
    assert text == f"typehash={JAZZY[DISCOVERY_TYPE]};"
