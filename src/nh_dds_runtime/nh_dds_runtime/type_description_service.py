"""``<node>/get_type_description`` (type_description_interfaces/srv/GetTypeDescription), as
rcl serves it for every Jazzy node unless ``start_type_description_service`` (read-only,
default true) is false.

rcl looks the requested hash up among the types the node uses (its publishers' and
subscriptions' messages, its services' and clients' service types); the type name in
the request is not consulted. A malformed hash is "Failed to parse type hash", an
unknown one "Type not currently in use by this node".
"""

from __future__ import annotations

import re
from typing import Any

from .interfaces import import_message, import_service, type_hash
from .logger import get_logger
from .parameters import Parameter, ParameterDescriptor
from .qos import qos_profile_services_default
from .type_description import type_description, type_sources

__all__ = ["START_PARAMETER", "TypeDescriptionService"]

START_PARAMETER = "start_type_description_service"
SERVICE_TYPE = "type_description_interfaces/srv/GetTypeDescription"
_HASH = re.compile(r"^RIHS01_[0-9a-f]{64}$")


class TypeDescriptionService:
    """Declares ``start_type_description_service`` and, if true, serves the node's types."""

    def __init__(self, node: Any) -> None:
        self._node = node
        if not node.has_parameter(START_PARAMETER):
            node.declare_parameter(START_PARAMETER, True, ParameterDescriptor(
                name=START_PARAMETER, type=Parameter.Type.BOOL.value, read_only=True,
                description="If enabled, start the ~/get_type_description service."))
        self.enabled = node.get_parameter(START_PARAMETER).value is True
        self._source = import_message("type_description_interfaces/msg/TypeSource")
        if self.enabled:
            node.create_service(import_service(SERVICE_TYPE),
                                f"{node.get_name()}/get_type_description", self._handle,
                                qos_profile=qos_profile_services_default)

    def _handle(self, request: Any, response: Any) -> Any:
        response.successful = False
        if not _HASH.match(request.type_hash):
            get_logger("rcl").error(f"Failed to parse type hash '{request.type_hash}'")
            response.failure_reason = "Failed to parse type hash"
            return response
        name = next((n for n in self._node._types_in_use() if type_hash(n) == request.type_hash),
                    None)
        if name is None:
            response.failure_reason = "Type not currently in use by this node"
            return response
        response.type_description = description_message(name)
        if request.include_type_sources:
            response.type_sources = [
                self._source(type_name=t, encoding=e, raw_file_contents=text)
                for t, e, text in type_sources(name)]
        response.successful = True
        return response


def description_message(name: str) -> Any:
    """The description as a type_description_interfaces/msg/TypeDescription message."""
    td = import_message("type_description_interfaces/msg/TypeDescription")
    individual = import_message("type_description_interfaces/msg/IndividualTypeDescription")
    field = import_message("type_description_interfaces/msg/Field")
    field_type = import_message("type_description_interfaces/msg/FieldType")

    def build(d: dict[str, Any]) -> Any:
        return individual(type_name=d["type_name"], fields=[
            field(name=f["name"], type=field_type(**f["type"]), default_value=f["default_value"])
            for f in d["fields"]])

    description = type_description(name)
    return td(type_description=build(description["type_description"]),
              referenced_type_descriptions=[build(d) for d in
                                            description["referenced_type_descriptions"]])
