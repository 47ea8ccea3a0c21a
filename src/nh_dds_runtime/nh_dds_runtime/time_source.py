"""``use_sim_time``: drive a node's ROS clock from ``/clock`` (rclpy's TimeSource).

The parameter is declared on every node (False unless overridden). When true the node
subscribes to ``/clock`` (rosgraph_msgs/msg/Clock, keep-last 1, best effort, exactly
rclpy's QoS) and every attached ROSClock returns the last received time.
"""

from __future__ import annotations

from typing import Any

from .clock import S_TO_NS, ROSClock
from .interfaces import import_message
from .parameters import Parameter, SetParametersResult
from .qos import QoSProfile, ReliabilityPolicy

__all__ = ["CLOCK_TOPIC", "USE_SIM_TIME_NAME", "TimeSource"]

CLOCK_TOPIC = "/clock"
USE_SIM_TIME_NAME = "use_sim_time"
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)


class TimeSource:
    def __init__(self, node: Any) -> None:
        self._node = node
        self._clocks: list[ROSClock] = []
        self._sub = None
        self._active = False
        self._last_ns: int | None = None
        if not node.has_parameter(USE_SIM_TIME_NAME):
            node.declare_parameter(USE_SIM_TIME_NAME, False)
        node.add_on_set_parameters_callback(self._validate)
        node.add_post_set_parameters_callback(self._apply)
        self.ros_time_is_active = bool(node.get_parameter(USE_SIM_TIME_NAME).value)

    @property
    def ros_time_is_active(self) -> bool:
        return self._active

    @ros_time_is_active.setter
    def ros_time_is_active(self, enabled: bool) -> None:
        if enabled == self._active:
            return
        self._active = enabled
        for clock in self._clocks:
            clock._set_ros_time_is_active(enabled)
        if enabled:
            clock_type = import_message("rosgraph_msgs/msg/Clock")
            self._sub = self._node.create_subscription(
                clock_type, CLOCK_TOPIC, self._on_clock, CLOCK_QOS
            )
        elif self._sub is not None:
            self._node.destroy_subscription(self._sub)
            self._sub = None

    def attach_clock(self, clock: ROSClock) -> None:
        if not isinstance(clock, ROSClock):
            raise ValueError("Only clocks with type ROS_TIME can be attached.")
        if self._last_ns is not None:
            clock.set_ros_time_override(self._last_ns)
        clock._set_ros_time_is_active(self._active)
        self._clocks.append(clock)

    def detach_node(self) -> None:
        if self._sub is not None:
            self._node.destroy_subscription(self._sub)
            self._sub = None

    def _on_clock(self, msg: Any) -> None:
        ns = msg.clock.sec * S_TO_NS + msg.clock.nanosec
        self._last_ns = ns
        for clock in self._clocks:
            clock.set_ros_time_override(ns)

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        for p in params:
            if p.name == USE_SIM_TIME_NAME and p.type_ != Parameter.Type.BOOL:
                return SetParametersResult(successful=False,
                                           reason="use_sim_time parameter must be a boolean")
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        for p in params:
            if p.name == USE_SIM_TIME_NAME and p.type_ == Parameter.Type.BOOL:
                self.ros_time_is_active = p.value
