"""Time/Duration/Clock and the rclpy-shaped module object."""

from __future__ import annotations

import time

import pytest
from nh_dds_runtime.seam import ClockType, Duration, Node, Time, import_message, rclpy


def test_time_and_duration_arithmetic() -> None:
    t = Time(seconds=1, nanoseconds=500_000_000, clock_type=ClockType.ROS_TIME)
    assert t.nanoseconds == 1_500_000_000 and t.seconds_nanoseconds() == (1, 500_000_000)
    msg = t.to_msg()
    assert type(msg) is import_message("builtin_interfaces/msg/Time")
    assert (msg.sec, msg.nanosec) == (1, 500_000_000)
    assert Time.from_msg(msg) == t
    later = t + Duration(seconds=0.25)
    assert later - t == Duration(nanoseconds=250_000_000)
    assert later > t and (later - Duration(seconds=0.25)) == t
    with pytest.raises(TypeError):
        _ = t < Time(clock_type=ClockType.SYSTEM_TIME)
    with pytest.raises(ValueError):
        Time(seconds=-1)
    d = Duration(seconds=-1.5)
    assert d.nanoseconds == -1_500_000_000
    assert Duration.from_msg(Duration(seconds=2).to_msg()) == Duration(seconds=2)


def test_node_clock_is_ros_time_following_system_time(ros) -> None:
    node = Node("clocked")
    now = node.get_clock().now()
    assert now.clock_type == ClockType.ROS_TIME
    assert abs(now.nanoseconds - time.time_ns()) < 1_000_000_000


def test_rclpy_module_shape(ros) -> None:
    assert rclpy.ok()
    assert rclpy.utilities.remove_ros_args(["p", "--ros-args", "-p", "a:=1", "--", "x"]) == [
        "p", "x"]
    assert rclpy.executors.ExternalShutdownException.__name__ == "ExternalShutdownException"
    assert rclpy.qos.QoSProfile(depth=3).depth == 3
    assert rclpy.node.Node is Node
    assert rclpy.logging.get_logger("x").name == "x"
    with pytest.raises(RuntimeError, match="only be called once"):
        rclpy.init(args=[])
    rclpy.shutdown()
    assert not rclpy.ok()
    with pytest.raises(rclpy.exceptions.NotInitializedException):
        Node("too_late")
