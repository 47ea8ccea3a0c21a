"""ROS command-line arguments with rcl's ``arguments.c`` semantics.

``--ros-args`` opens a ROS scope that ``--`` closes; inside it ``-p/--param``,
``-r/--remap``, ``--params-file``, ``--log-level``, ``-e/--enclave`` and the logging
switches are understood. Parameter files and ``-p`` rules feed one ordered override
table (later assignments win, see :class:`ParamOverrides`). Anything else inside the
scope is an unknown ROS argument, which rclpy turns into an error at init; here
:func:`parse_ros_args` raises with the offending arguments named.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

from .params_yaml import ParamOverrides, ParamsFileError, load_params_file, parse_param_value

__all__ = ["RemapRule", "RosArgs", "RosArgsError", "parse_ros_args", "remove_ros_args"]

ROS_ARGS_FLAG = "--ros-args"
END_TOKEN = "--"
_LOG_LEVELS = {"debug": 10, "info": 20, "warn": 30, "warning": 30, "error": 40, "fatal": 50,
               "unset": 0}
_LOG_SWITCHES = {
    f"--{prefix}-{what}"
    for prefix in ("enable", "disable")
    for what in ("stdout-logs", "rosout-logs", "external-lib-logs")
}
_VALUE_FLAGS = ("--log-file-name", "--log-config-file")
_KNOWN = ("-p/--param NAME:=VALUE, -r/--remap FROM:=TO, --params-file FILE, "
          "--log-level [LOGGER:=]LEVEL, -e/--enclave ENCLAVE, --log-file-name, "
          "--log-config-file, --enable/--disable-{stdout,rosout,external-lib}-logs")
_TOKEN = r"[A-Za-z_][A-Za-z0-9_]*"
_PARAM_NAME = re.compile(rf"^{_TOKEN}([./]{_TOKEN})*$")
_NODE_PREFIX = re.compile(r"^(\*\*|\*|[A-Za-z_][A-Za-z0-9_]*)$")


class RosArgsError(ValueError):
    """Malformed or unknown ROS command-line arguments."""


@dataclass(frozen=True)
class RemapRule:
    """``[node:]match:=replacement``; kind is ``topic``, ``node`` or ``namespace``."""

    kind: str
    match: str | None
    replacement: str
    node: str | None = None

    def applies_to(self, node_name: str) -> bool:
        return self.node is None or self.node == node_name


@dataclass
class RosArgs:
    """Everything rcl extracts from one argument vector."""

    remaps: list[RemapRule] = field(default_factory=list)
    params: ParamOverrides = field(default_factory=ParamOverrides)
    param_files: list[str] = field(default_factory=list)
    log_level: int | None = None
    logger_levels: dict[str, int] = field(default_factory=dict)
    enclave: str | None = None
    non_ros_args: list[str] = field(default_factory=list)
    unknown_ros_args: list[str] = field(default_factory=list)


def _parse_remap(rule: str, flag: str) -> RemapRule:
    if ":=" not in rule:
        raise RosArgsError(
            f"--ros-args: malformed remap rule '{flag} {rule}': expected FROM:=TO "
            "(e.g. -r chatter:=/other or -r __node:=new_name)"
        )
    lhs, replacement = rule.split(":=", 1)
    node = None
    if ":" in lhs and not lhs.startswith("rosservice://") and not lhs.startswith("rostopic://"):
        node, lhs = lhs.split(":", 1)
        if not _NODE_PREFIX.match(node):
            raise RosArgsError(f"--ros-args: '{flag} {rule}': invalid node name prefix '{node}'")
    for scheme in ("rostopic://", "rosservice://"):
        if lhs.startswith(scheme):
            lhs = lhs[len(scheme):]
    if not lhs or not replacement:
        raise RosArgsError(
            f"--ros-args: malformed remap rule '{flag} {rule}': both sides of ':=' are required"
        )
    if lhs in ("__node", "__name"):
        if not re.fullmatch(_TOKEN, replacement):
            raise RosArgsError(
                f"--ros-args: '{flag} {rule}': '{replacement}' is not a valid node name"
            )
        return RemapRule("node", None, replacement, node)
    if lhs == "__ns":
        if not replacement.startswith("/"):
            raise RosArgsError(
                f"--ros-args: '{flag} {rule}': namespace '{replacement}' must be absolute "
                "(start with '/')"
            )
        return RemapRule("namespace", None, replacement, node)
    if lhs.startswith("__"):
        raise RosArgsError(f"--ros-args: '{flag} {rule}': unknown special name '{lhs}'")
    return RemapRule("topic", lhs, replacement, node)


def _parse_param_rule(rule: str, flag: str, overrides: ParamOverrides) -> None:
    if ":=" not in rule:
        raise RosArgsError(
            f"--ros-args: malformed parameter override '{flag} {rule}': expected NAME:=VALUE "
            "with a YAML value (e.g. -p gain:=2.0)"
        )
    lhs, text = rule.split(":=", 1)
    node = "/**"
    if ":" in lhs:
        node, lhs = lhs.split(":", 1)
        if not _NODE_PREFIX.match(node):
            raise RosArgsError(f"--ros-args: '{flag} {rule}': invalid node name prefix '{node}'")
    if not _PARAM_NAME.match(lhs):
        raise RosArgsError(
            f"--ros-args: '{flag} {rule}': '{lhs}' is not a valid parameter name"
        )
    try:
        value = parse_param_value(text, f"--ros-args '{flag} {rule}': parameter '{lhs}'")
    except ParamsFileError as exc:
        raise RosArgsError(str(exc)) from None
    overrides.set(node, lhs, value, f"'{flag} {rule}'")


def _parse_log_level(text: str, args: RosArgs) -> None:
    if ":=" in text:
        name, level = text.split(":=", 1)
        if not name:
            raise RosArgsError(f"--ros-args: '--log-level {text}': empty logger name")
    else:
        name, level = None, text
    value = _LOG_LEVELS.get(level.lower())
    if value is None:
        raise RosArgsError(
            f"--ros-args: '--log-level {text}': '{level}' is not a log level "
            "(debug, info, warn, error, fatal, unset)"
        )
    if name is None:
        args.log_level = value
    else:
        args.logger_levels[name] = value


def parse_ros_args(argv: Sequence[str] | None, *, strict: bool = True) -> RosArgs:
    """Parse an argument vector (``argv[0]`` included, if any) like ``rcl_parse_arguments``.

    With ``strict`` (rclpy.init / Node behaviour) unknown arguments inside ``--ros-args``
    raise :class:`RosArgsError`; otherwise they are collected in ``unknown_ros_args``.
    """
    argv = list(sys.argv if argv is None else argv)
    out = RosArgs()
    in_ros = False
    i = 0
    while i < len(argv):
        arg = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if not in_ros:
            if arg == ROS_ARGS_FLAG:
                in_ros = True
            else:
                out.non_ros_args.append(arg)
            i += 1
            continue
        if arg == ROS_ARGS_FLAG:
            i += 1
            continue
        if arg == END_TOKEN:
            in_ros = False
            i += 1
            continue
        takes_value = arg in ("-p", "--param", "-r", "--remap", "--params-file", "--log-level",
                              "-e", "--enclave", *_VALUE_FLAGS)
        if takes_value and nxt is None:
            raise RosArgsError(f"--ros-args: '{arg}' at the end of the arguments needs a value")
        if arg in ("-p", "--param"):
            _parse_param_rule(nxt, arg, out.params)
        elif arg in ("-r", "--remap"):
            out.remaps.append(_parse_remap(nxt, arg))
        elif arg == "--params-file":
            try:
                load_params_file(nxt, out.params)
            except ParamsFileError as exc:
                raise RosArgsError(str(exc)) from None
            out.param_files.append(nxt)
        elif arg == "--log-level":
            _parse_log_level(nxt, out)
        elif arg in ("-e", "--enclave"):
            out.enclave = nxt
        elif arg in _VALUE_FLAGS:
            pass
        elif arg in _LOG_SWITCHES:
            i += 1
            continue
        else:
            out.unknown_ros_args.append(arg)
            i += 1
            continue
        i += 2
    if strict and out.unknown_ros_args:
        raise RosArgsError(
            f"--ros-args: unknown ROS argument(s) {out.unknown_ros_args}; "
            f"understood are: {_KNOWN}"
        )
    return out


def remove_ros_args(args: Sequence[str] | None = None) -> list[str]:
    """``args`` without the ROS-specific ones (rclpy.utilities.remove_ros_args)."""
    return parse_ros_args(args, strict=False).non_ros_args
