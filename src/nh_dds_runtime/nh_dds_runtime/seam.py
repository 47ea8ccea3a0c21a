"""The one place node code chooses its ROS backend.

    from nh_dds_runtime.seam import rclpy, Node, QoSProfile, ..., import_message, BACKEND
    JointState = import_message("sensor_msgs/msg/JointState")
    SetBool = import_service("std_srvs/srv/SetBool")

``NH_ROS_BACKEND``:
  * ``auto`` (default): the real ``rclpy`` if it imports, else this package's runtime.
    If rclpy is installed but broken (e.g. ROS sourced for another Python version) the
    runtime is used and a warning says why.
  * ``rclpy``: the real rclpy or a clear ImportError.
  * ``dds``: this package's runtime (Cyclone DDS), even if rclpy exists.

On the rclpy backend every exported name is rclpy's own object and ``import_message``
/ ``import_service`` import the generated ROS package (``sensor_msgs.msg.JointState``,
``std_srvs.srv.SetBool``); nothing of this runtime (or cyclonedds) is imported.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from typing import Any

__all__ = [
    "BACKEND",
    "Clock",
    "ClockType",
    "DurabilityPolicy",
    "Duration",
    "ExternalShutdownException",
    "HistoryPolicy",
    "MultiThreadedExecutor",
    "Node",
    "Parameter",
    "ParameterDescriptor",
    "QoSProfile",
    "ReliabilityPolicy",
    "SingleThreadedExecutor",
    "Time",
    "import_message",
    "import_service",
    "qos_profile_sensor_data",
    "qos_profile_system_default",
    "rclpy",
    "remove_ros_args",
]

_CHOICES = ("auto", "rclpy", "dds")


def _requested() -> str:
    choice = os.environ.get("NH_ROS_BACKEND", "auto").strip().lower() or "auto"
    if choice not in _CHOICES:
        raise ImportError(
            f"NH_ROS_BACKEND={os.environ.get('NH_ROS_BACKEND')!r} is not one of {_CHOICES}"
        )
    return choice


class _ShimmedRclpy(ImportError):
    """``rclpy`` is this runtime itself, through ``rclpy_shim``'s import hook."""


def _rclpy_names() -> dict[str, Any]:
    import rclpy

    if getattr(rclpy, "__nh_dds_runtime__", False):
        raise _ShimmedRclpy("'rclpy' is nh_dds_runtime's rclpy shim, not a real rclpy")
    import rclpy.executors
    import rclpy.utilities
    from rclpy.clock import Clock, ClockType
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
        qos_profile_system_default,
    )
    from rclpy.time import Time

    try:
        from rcl_interfaces.msg import ParameterDescriptor
    except ImportError:  # pragma: no cover - incomplete ROS install
        ParameterDescriptor = None  # noqa: N806

    def generated(name: str, kind: str) -> type:
        """``pkg/<kind>/Type`` (or ``pkg/Type``) -> the rosidl-generated class."""
        parts = re.split(r"[/.]", name.strip())
        if len(parts) == 2:
            parts = [parts[0], kind, parts[1]]
        if len(parts) != 3 or parts[1] != kind:
            raise ImportError(f"'{name}' is not a {kind} type name (expected pkg/{kind}/Type)")
        module = importlib.import_module(f"{parts[0]}.{parts[1]}")
        try:
            return getattr(module, parts[2])
        except AttributeError:
            raise ImportError(f"{parts[0]}.{parts[1]} has no {kind} {parts[2]}") from None

    def import_message(name: str) -> type:
        return generated(name, "msg")

    def import_service(name: str) -> type:
        return generated(name, "srv")

    return {
        "BACKEND": "rclpy",
        "rclpy": rclpy,
        "Node": Node,
        "QoSProfile": QoSProfile,
        "ReliabilityPolicy": ReliabilityPolicy,
        "DurabilityPolicy": DurabilityPolicy,
        "HistoryPolicy": HistoryPolicy,
        "qos_profile_sensor_data": qos_profile_sensor_data,
        "qos_profile_system_default": qos_profile_system_default,
        "Time": Time,
        "Duration": Duration,
        "Clock": Clock,
        "ClockType": ClockType,
        "Parameter": Parameter,
        "ParameterDescriptor": ParameterDescriptor,
        "ExternalShutdownException": rclpy.executors.ExternalShutdownException,
        "SingleThreadedExecutor": rclpy.executors.SingleThreadedExecutor,
        "MultiThreadedExecutor": rclpy.executors.MultiThreadedExecutor,
        "remove_ros_args": rclpy.utilities.remove_ros_args,
        "import_message": import_message,
        "import_service": import_service,
    }


def _dds_names() -> dict[str, Any]:
    from . import clock, executor, parameters, qos
    from .api import rclpy
    from .arguments import remove_ros_args
    from .interfaces import import_message, import_service
    from .node import Node

    return {
        "BACKEND": "dds",
        "rclpy": rclpy,
        "Node": Node,
        "QoSProfile": qos.QoSProfile,
        "ReliabilityPolicy": qos.ReliabilityPolicy,
        "DurabilityPolicy": qos.DurabilityPolicy,
        "HistoryPolicy": qos.HistoryPolicy,
        "qos_profile_sensor_data": qos.qos_profile_sensor_data,
        "qos_profile_system_default": qos.qos_profile_system_default,
        "Time": clock.Time,
        "Duration": clock.Duration,
        "Clock": clock.Clock,
        "ClockType": clock.ClockType,
        "Parameter": parameters.Parameter,
        "ParameterDescriptor": parameters.ParameterDescriptor,
        "ExternalShutdownException": executor.ExternalShutdownException,
        "SingleThreadedExecutor": executor.SingleThreadedExecutor,
        "MultiThreadedExecutor": executor.MultiThreadedExecutor,
        "remove_ros_args": remove_ros_args,
        "import_message": import_message,
        "import_service": import_service,
    }


def _select() -> dict[str, Any]:
    choice = _requested()
    if choice == "dds":
        return _dds_names()
    try:
        return _rclpy_names()
    except ImportError as exc:
        if isinstance(exc, _ShimmedRclpy) and choice == "auto":
            return _dds_names()
        if choice == "rclpy":
            raise ImportError(
                f"NH_ROS_BACKEND=rclpy but rclpy cannot be imported ({exc}); source a ROS 2 "
                "Jazzy installation for this Python, or use NH_ROS_BACKEND=dds"
            ) from exc
        missing = isinstance(exc, ModuleNotFoundError) and exc.name == "rclpy"
        if not missing:
            print(
                f"[nh_dds_runtime.seam] rclpy is installed but failed to import ({exc}); "
                "using the Cyclone DDS runtime (set NH_ROS_BACKEND to choose explicitly)",
                file=sys.stderr,
            )
        return _dds_names()


_names = _select()
BACKEND = _names["BACKEND"]
rclpy = _names["rclpy"]
Node = _names["Node"]
QoSProfile = _names["QoSProfile"]
ReliabilityPolicy = _names["ReliabilityPolicy"]
DurabilityPolicy = _names["DurabilityPolicy"]
HistoryPolicy = _names["HistoryPolicy"]
qos_profile_sensor_data = _names["qos_profile_sensor_data"]
qos_profile_system_default = _names["qos_profile_system_default"]
Time = _names["Time"]
Duration = _names["Duration"]
Clock = _names["Clock"]
ClockType = _names["ClockType"]
Parameter = _names["Parameter"]
ParameterDescriptor = _names["ParameterDescriptor"]
ExternalShutdownException = _names["ExternalShutdownException"]
SingleThreadedExecutor = _names["SingleThreadedExecutor"]
MultiThreadedExecutor = _names["MultiThreadedExecutor"]
remove_ros_args = _names["remove_ros_args"]
import_message = _names["import_message"]
import_service = _names["import_service"]
