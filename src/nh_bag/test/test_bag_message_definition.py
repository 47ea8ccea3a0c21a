"""Schema text in rosbag2's concatenated ros2msg layout, and parsing it back."""

from __future__ import annotations

import pytest

# rosbags (pip, requirements.lock) parses the definitions; a minimal ROS Python lacks it,
# then this module skips.
pytest.importorskip("rosbags")

from bag_samples import NH_REDUCED, nh_msgs_sources
from nh_bag.message_definition import (
    DELIMITER,
    generated_msg_text,
    message_definition_text,
    msg_dependencies,
    split_message_definition,
    types_from_schema,
)
from rosbags.typesys import Stores, get_types_from_msg, get_typestore


@pytest.fixture(scope="module")
def jazzy():
    return get_typestore(Stores.ROS2_JAZZY)


def test_reproduces_rosbag2s_own_unit_test_expectation():
    # rosbag2_cpp test_local_message_definition_source.cpp, can_find_msg_deps
    sources = {
        "rosbag2_test_msgdefs/msg/ComplexMsg": "rosbag2_test_msgdefs/BasicMsg b\n",
        "rosbag2_test_msgdefs/msg/BasicMsg": "float32 c\n",
    }
    text = message_definition_text("rosbag2_test_msgdefs/ComplexMsg", None, sources)
    assert text == (
        "rosbag2_test_msgdefs/BasicMsg b\n"
        "\n"
        "================================================================================\n"
        "MSG: rosbag2_test_msgdefs/BasicMsg\n"
        "float32 c\n"
    )


def test_dependencies_follow_rosbag2s_regex():
    text = "# Header comment\nHeader header\nPoint[] pts\nstring<=8 name\nuint8 A = 1\n" \
           "geometry_msgs/Pose[3] poses\n  float64 x\n"
    assert msg_dependencies(text, "my_pkg") == {
        "my_pkg/Header",
        "my_pkg/Point",
        "geometry_msgs/Pose",
    }


def test_joint_state_definition_exact(jazzy):
    text = message_definition_text("sensor_msgs/msg/JointState", jazzy)
    assert text == (
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"
        f"\n{DELIMITER}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
        f"\n{DELIMITER}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
    )


def test_odometry_dependencies_depth_first_sorted_deduplicated(jazzy):
    text = message_definition_text("nav_msgs/msg/Odometry", jazzy)
    heads = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert heads == [
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    ]
    assert text.count(DELIMITER) == len(heads)
    assert "float64[36] covariance" in text


def test_custom_type_uses_original_msg_text_with_comments_and_constants(store):
    source = nh_msgs_sources()[NH_REDUCED]
    text = message_definition_text(NH_REDUCED, store, {NH_REDUCED: source})
    assert text.startswith(source)
    assert "uint8 STATUS_SINGULAR = 1" in text
    assert text[len(source):].startswith(f"\n{DELIMITER}\nMSG: std_msgs/Header\n")
    generated = generated_msg_text(NH_REDUCED, store)
    assert generated.splitlines()[:4] == [
        "uint8 STATUS_OK=0", "uint8 STATUS_SINGULAR=1", "uint8 STATUS_INVALID_STATE=2",
        "std_msgs/Header header",
    ]


def test_generated_text_keeps_bounds_and_constants_and_parses_back():
    store = get_typestore(Stores.ROS2_JAZZY)
    source = ("int32 NEG=-3\nstring GREETING=\"hi there\"\nbool FLAG=true\n"
              "string<=5 short\nint8[<=4] few\nfloat64[3] xyz\nbyte b\nchar c\n"
              "geometry_msgs/Point[] pts\n")
    store.register(get_types_from_msg(source, "demo_msgs/msg/Bounded"))
    generated = generated_msg_text("demo_msgs/msg/Bounded", store)
    assert "string<=5 short" in generated and "int8[<=4] few" in generated
    assert "float64[3] xyz" in generated and "byte b" in generated
    reparsed = get_types_from_msg(generated, "demo_msgs/msg/Bounded")["demo_msgs/msg/Bounded"]
    assert reparsed == store.fielddefs["demo_msgs/msg/Bounded"]


def test_split_and_parse_schema_back_into_types(jazzy):
    text = message_definition_text("nav_msgs/msg/Odometry", jazzy)
    blocks = split_message_definition(text, "nav_msgs/msg/Odometry")
    assert blocks[0][0] == "nav_msgs/msg/Odometry" and len(blocks) == 10
    types = types_from_schema("nav_msgs/msg/Odometry", "ros2msg", text)
    for name, definition in types.items():
        assert definition == jazzy.fielddefs[name], name


def test_unknown_type_raises(jazzy):
    with pytest.raises(KeyError, match="not in the typestore"):
        message_definition_text("nope_msgs/msg/Missing", jazzy)
