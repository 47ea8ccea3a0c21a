"""A node's parameters on the ROS graph: the six rcl_interfaces services and
``/parameter_events``, with rclpy's semantics (what ``ros2 param`` talks to).

Services (``<node>/describe_parameters``, ``get_parameter_types``, ``get_parameters``,
``list_parameters``, ``set_parameters``, ``set_parameters_atomically``), rclpy's rules:
a request naming an undeclared parameter gets an empty answer (describe, get, types);
``set_parameters`` sets each parameter atomically on its own and reports each result,
an undeclared one as a failure with the reason; a read-only parameter is refused with
"Trying to set a read-only parameter: NAME.".

``/parameter_events`` (rcl_interfaces/msg/ParameterEvent, keep-last 1000, reliable,
volatile): one event per declared parameter and per successful set, stamped with the
node's clock.
"""

from __future__ import annotations

from typing import Any

from .interfaces import import_message, import_service
from .parameters import (
    Parameter,
    ParameterNotDeclaredException,
    ParameterUninitializedException,
    SetParametersResult,
)
from .qos import qos_profile_parameter_events, qos_profile_parameters

__all__ = ["PARAMETER_EVENTS_TOPIC", "ParameterEventPublisher", "ParameterService"]

PARAMETER_EVENTS_TOPIC = "/parameter_events"
_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters",
             "list_parameters", "set_parameters", "set_parameters_atomically")
_TYPES = {"describe_parameters": "DescribeParameters", "get_parameter_types": "GetParameterTypes",
          "get_parameters": "GetParameters", "list_parameters": "ListParameters",
          "set_parameters": "SetParameters",
          "set_parameters_atomically": "SetParametersAtomically"}


class ParameterEventPublisher:
    """Publishes a node's parameter changes on ``/parameter_events``."""

    def __init__(self, node: Any) -> None:
        self._node = node
        self._event = import_message("rcl_interfaces/msg/ParameterEvent")
        self._publisher = node.create_publisher(self._event, PARAMETER_EVENTS_TOPIC,
                                                qos_profile_parameter_events)

    def __call__(self, new: list[Parameter], changed: list[Parameter],
                 deleted: list[Parameter]) -> None:
        self._publisher.publish(self._event(
            stamp=self._node.get_clock().now().to_msg(),
            node=self._node.get_fully_qualified_name(),
            new_parameters=[p.to_parameter_msg() for p in new],
            changed_parameters=[p.to_parameter_msg() for p in changed],
            deleted_parameters=[p.to_parameter_msg() for p in deleted]))


class ParameterService:
    """The six parameter services of one node (names relative to the node's namespace)."""

    def __init__(self, node: Any) -> None:
        self._node = node
        for name in _SERVICES:
            srv = import_service(f"rcl_interfaces/srv/{_TYPES[name]}")
            node.create_service(srv, f"{node.get_name()}/{name}", getattr(self, f"_{name}"),
                                qos_profile=qos_profile_parameters)

    def _describe_parameters(self, request: Any, response: Any) -> Any:
        try:
            response.descriptors = [self._node.describe_parameter(n) for n in request.names]
        except ParameterNotDeclaredException:
            response.descriptors = []
        return response

    def _get_parameters(self, request: Any, response: Any) -> Any:
        try:
            response.values = [self._node.get_parameter(n).get_parameter_value()
                               for n in request.names]
        except (ParameterNotDeclaredException, ParameterUninitializedException):
            response.values = []
        return response

    def _get_parameter_types(self, request: Any, response: Any) -> Any:
        try:
            response.types = [self._node.get_parameter_type(n).value for n in request.names]
        except ParameterNotDeclaredException:
            response.types = []
        return response

    def _list_parameters(self, request: Any, response: Any) -> Any:
        response.result = self._node.list_parameters(list(request.prefixes), request.depth)
        return response

    def _set_parameters(self, request: Any, response: Any) -> Any:
        response.results = [self._set_atomically([p]) for p in request.parameters]
        return response

    def _set_parameters_atomically(self, request: Any, response: Any) -> Any:
        response.result = self._set_atomically(request.parameters)
        return response

    def _set_atomically(self, messages: list[Any]) -> Any:
        try:
            return self._node.set_parameters_atomically(
                [Parameter.from_parameter_msg(m) for m in messages])
        except ParameterNotDeclaredException as exc:
            return SetParametersResult(successful=False, reason=str(exc))
