"""Node/topic name validation, expansion and remapping (rcl semantics).

``chatter`` in node ``/ns/talker`` expands to ``/ns/chatter``, ``~/odom`` to
``/ns/talker/odom``; remap rules are expanded the same way before they are compared,
node-local rules (``--ros-args`` of the node) before global ones, first match wins.
A ROS topic ``/x`` is the DDS topic ``rt/x``; a service ``/s`` is the DDS topics
``rq/sRequest`` (requests) and ``rr/sReply`` (responses).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

from .arguments import RemapRule

__all__ = [
    "InvalidNameError",
    "dds_service_topic_names",
    "dds_topic_name",
    "expand_topic_name",
    "remap_name",
    "remap_node",
    "validate_namespace",
    "validate_node_name",
]

_TOKEN = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
MAX_NAME_LENGTH = 255


class InvalidNameError(ValueError):
    """A node name, namespace or topic name breaks the ROS 2 naming rules."""


def validate_node_name(name: str) -> str:
    if not name:
        raise InvalidNameError("Invalid node name: node name must not be empty")
    if not _TOKEN.match(name):
        raise InvalidNameError(
            f"Invalid node name: '{name}': node names contain only letters, digits and "
            "underscores and must not start with a digit"
        )
    if len(name) > MAX_NAME_LENGTH:
        raise InvalidNameError(f"Invalid node name: '{name}' is longer than {MAX_NAME_LENGTH}")
    return name


def _check_tokens(path: str, error: str, hint: str = "") -> None:
    """Every '/'-separated token of ``path`` must be a name token (``_TOKEN``)."""
    for token in path.split("/"):
        if not _TOKEN.match(token):
            raise InvalidNameError(
                f"{error}: token '{token}' must be letters, digits and underscores, "
                f"not starting with a digit{hint}"
            )


def validate_namespace(namespace: str | None) -> str:
    """Return the absolute namespace (rcl accepts '' and relative namespaces)."""
    ns = namespace or "/"
    if not ns.startswith("/"):
        ns = "/" + ns
    if ns != "/":
        if ns.endswith("/"):
            raise InvalidNameError(f"Invalid namespace: '{ns}' must not end with '/'")
        _check_tokens(ns[1:], f"Invalid namespace: '{ns}'")
    return ns


def _fqn(namespace: str, node: str) -> str:
    return f"/{node}" if namespace == "/" else f"{namespace}/{node}"


def expand_topic_name(name: str, node_name: str, namespace: str) -> str:
    """Fully qualified topic name (rcl_expand_topic_name + validation)."""
    if not name:
        raise InvalidNameError("Invalid topic name: topic name must not be empty")
    original = name
    name = (
        name.replace("{node}", node_name)
        .replace("{namespace}", namespace)
        .replace("{ns}", namespace)
    )
    if "{" in name or "}" in name:
        raise InvalidNameError(f"Invalid topic name: '{original}' has an unknown substitution")
    if name.startswith("~"):
        if name != "~" and not name.startswith("~/"):
            raise InvalidNameError(f"Invalid topic name: '{original}': '~' must be followed by '/'")
        name = _fqn(namespace, node_name) + name[1:]
    elif not name.startswith("/"):
        name = ("" if namespace == "/" else namespace) + "/" + name
    if name.endswith("/") and name != "/":
        raise InvalidNameError(f"Invalid topic name: '{original}' must not end with '/'")
    _check_tokens(name[1:], f"Invalid topic name: '{original}'", " (no '//', no '~' inside)")
    if len(name) > MAX_NAME_LENGTH:
        raise InvalidNameError(f"Invalid topic name: '{original}' is too long")
    return name


def remap_name(
    fqn: str, node_name: str, namespace: str, rule_sets: Iterable[Iterable[RemapRule]]
) -> str:
    """Apply the first matching topic remap rule (local rule set first)."""
    for rules in rule_sets:
        for rule in rules:
            if rule.kind != "topic" or not rule.applies_to(node_name):
                continue
            if expand_topic_name(rule.match, node_name, namespace) == fqn:
                return expand_topic_name(rule.replacement, node_name, namespace)
    return fqn


def remap_node(
    node_name: str, namespace: str, rule_sets: Iterable[Iterable[RemapRule]]
) -> tuple[str, str]:
    """Apply ``__node`` / ``__ns`` rules (matched against the original node name)."""
    new_name, new_ns = node_name, namespace
    name_done = ns_done = False
    for rules in rule_sets:
        for rule in rules:
            if not rule.applies_to(node_name):
                continue
            if rule.kind == "node" and not name_done:
                new_name, name_done = rule.replacement, True
            elif rule.kind == "namespace" and not ns_done:
                new_ns, ns_done = rule.replacement, True
    return validate_node_name(new_name), validate_namespace(new_ns)


def dds_topic_name(fqn: str, avoid_ros_namespace_conventions: bool = False) -> str:
    """ROS topic ``/a/b`` is DDS topic ``rt/a/b`` (rmw's ros_topic_prefix)."""
    return fqn if avoid_ros_namespace_conventions else "rt" + fqn


def dds_service_topic_names(fqn: str, avoid_ros_namespace_conventions: bool = False
                            ) -> tuple[str, str]:
    """Service ``/a/s`` is requested on ``rq/a/sRequest`` and answered on ``rr/a/sReply``
    (rmw's ros_service_requester/response prefixes)."""
    if avoid_ros_namespace_conventions:
        return fqn + "Request", fqn + "Reply"
    return "rq" + fqn + "Request", "rr" + fqn + "Reply"
