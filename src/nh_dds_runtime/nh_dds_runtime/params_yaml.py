"""Parameter values from YAML, typed the way rcl_yaml_param_parser types them.

rcl reads unquoted scalars as bool (``true``/``yes``/``on``/``y`` ...), then int
(``strtoll`` base 0: ``10``, ``0x1f``, ``010``), then double (``strtod``: ``1e3``,
``.inf``), else string; quoted scalars and ``!!str`` are strings; keys stay strings
(so a parameter called ``y`` is not the boolean true). PyYAML's YAML 1.1 defaults
differ (``1e3`` is a str, ``2024-01-01`` a date), hence a dedicated loader built on
``yaml.SafeLoader``.

Deviation: rcl reads ``null``/``~`` as the strings "null"/"~"; here an empty value,
``null`` or ``~`` is rejected with a message naming the parameter (almost always a
mistake in a parameter file).
"""

from __future__ import annotations

import math
import re
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

__all__ = [
    "ParamOverride",
    "ParamOverrides",
    "ParamsFileError",
    "load_params_file",
    "parse_param_value",
]

PARAMS_KEY = "ros__parameters"


class ParamsFileError(ValueError):
    """A parameter file or ``-p`` value cannot be used."""


class _NoValue:
    def __repr__(self) -> str:
        return "null"


NO_VALUE = _NoValue()

_TRUE = {"Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON"}
_FALSE = {"N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF"}
_INT = re.compile(r"^\s*[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)$")
_FLOAT = re.compile(
    r"^\s*[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|inf(inity)?|nan)$", re.IGNORECASE
)
_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan}
for _s in (".inf", ".Inf", ".INF"):
    _SPECIAL[_s] = math.inf
    _SPECIAL["+" + _s] = math.inf
    _SPECIAL["-" + _s] = -math.inf


def rcl_scalar(text: str) -> Any:
    """Type an unquoted YAML scalar like rcl's ``get_value``."""
    if text in ("", "~", "null", "Null", "NULL"):
        return NO_VALUE
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    if _INT.match(text):
        body = text.strip()
        sign = -1 if body.startswith("-") else 1
        digits = body.lstrip("+-")
        if digits[:2] in ("0x", "0X"):
            value = int(digits[2:], 16)
        elif len(digits) > 1 and digits.startswith("0"):
            value = int(digits, 8)
        else:
            value = int(digits)
        value *= sign
        if -(2**63) <= value < 2**63:
            return value
    if text in _SPECIAL:
        return _SPECIAL[text]
    if _FLOAT.match(text):
        return float(text)
    return text


class _RclLoader(yaml.SafeLoader):
    """SafeLoader with rcl's scalar typing and string keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        self.flatten_mapping(node)
        mapping: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise yaml.constructor.ConstructorError(
                    None, None, "mapping keys must be plain strings", key_node.start_mark
                )
            mapping[str(key_node.value)] = self.construct_object(value_node, deep=deep)
        return mapping


_PLAIN_TAG = "tag:nh-dds-runtime,2024:rcl-plain"
_RclLoader.yaml_implicit_resolvers = {}
_RclLoader.add_implicit_resolver(_PLAIN_TAG, re.compile(r".*", re.DOTALL), None)
_RclLoader.add_constructor(
    _PLAIN_TAG, lambda loader, node: rcl_scalar(loader.construct_scalar(node))
)


def _load(text: str) -> Any:
    return yaml.load(text, Loader=_RclLoader)  # noqa: S506 - SafeLoader subclass


def _type_name(v: Any) -> str:
    return type(v).__name__


def check_value(value: Any, where: str) -> Any:
    """Accept bool/int/float/str or a homogeneous list of one of them (rcl's types)."""
    if value is NO_VALUE or value is None:
        raise ParamsFileError(f"{where} has no value (empty/null); give it a value or remove it")
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, bytes):
        return value
    if isinstance(value, list):
        kinds = set()
        for item in value:
            if isinstance(item, (dict, list)) or item is NO_VALUE or item is None:
                kind = "null" if item is None or item is NO_VALUE else _type_name(item)
                raise ParamsFileError(
                    f"{where} is a list containing a {kind} element; parameter arrays hold "
                    "only bools, ints, floats or strings"
                )
            kinds.add(bool if isinstance(item, bool) else type(item))
        if len(kinds) > 1:
            names = sorted(k.__name__ for k in kinds)
            raise ParamsFileError(
                f"{where} mixes element types {names}; parameter arrays must be homogeneous "
                "(write 1.0 instead of 1 in a float array)"
            )
        return value
    raise ParamsFileError(
        f"{where} has unsupported type {_type_name(value)}; use bool, int, float, str or a "
        "list of one of them"
    )


def parse_param_value(text: str, where: str) -> Any:
    """Parse the value of ``-p name:=value`` (YAML, rcl typing)."""
    try:
        value = _load(text) if text.strip() else NO_VALUE
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"{where}: value {text!r} is not valid YAML: {exc}") from None
    if isinstance(value, dict):
        raise ParamsFileError(f"{where}: value {text!r} is a mapping; expected a scalar or list")
    return check_value(value, where)


@dataclass(frozen=True)
class ParamOverride:
    """A parameter value from the command line, with where it came from."""

    value: Any
    origin: str


class ParamOverrides:
    """rcl_params_t: node-name pattern -> {parameter: override}, in first-seen order.

    Re-setting a parameter of an existing pattern updates it in place, so the order in
    which patterns are *first* seen decides precedence, exactly as in rcl + rclpy.
    """

    def __init__(self) -> None:
        self._nodes: OrderedDict[str, OrderedDict[str, ParamOverride]] = OrderedDict()

    def set(self, node_pattern: str, name: str, value: Any, origin: str) -> None:
        if not node_pattern.startswith("/"):
            node_pattern = "/" + node_pattern
        self._nodes.setdefault(node_pattern, OrderedDict())[name] = ParamOverride(value, origin)

    def merge(self, other: ParamOverrides) -> None:
        for pattern, params in other._nodes.items():
            for name, override in params.items():
                self.set(pattern, name, override.value, override.origin)

    def patterns(self) -> list[str]:
        return list(self._nodes)

    def for_node(self, node_fqn: str) -> dict[str, ParamOverride]:
        """Overrides that apply to ``node_fqn`` (``/*`` = one name level, ``/**`` = any)."""
        out: dict[str, ParamOverride] = {}
        for pattern, params in self._nodes.items():
            regex = re.escape(pattern).replace(r"/\*", r"(/\w+)").replace(r"\*", "*")
            if re.fullmatch(regex, node_fqn):
                out.update(params)
        return out

    def __bool__(self) -> bool:
        return bool(self._nodes)


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f"{prefix}.{key}" if prefix else key, sub, out)
    else:
        out[prefix] = value


def _join(path: list[str]) -> str:
    joined = "/".join(p.strip("/") for p in path if p.strip("/"))
    return "/" + joined


def load_params_file(path: str | Path, overrides: ParamOverrides | None = None) -> ParamOverrides:
    """Read a ROS 2 parameter file (``node:`` -> ``ros__parameters:`` -> values)."""
    file = Path(path)
    if not file.is_file():
        raise ParamsFileError(f"--params-file {path}: file not found")
    try:
        data = _load(file.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"--params-file {path}: YAML syntax error: {exc}") from None
    result = overrides if overrides is not None else ParamOverrides()
    if data is None or data is NO_VALUE:
        return result
    if not isinstance(data, dict):
        raise ParamsFileError(
            f"--params-file {path}: top level must map node names to "
            f"{{{PARAMS_KEY}: ...}}, got {_type_name(data)}"
        )

    def walk(node_path: list[str], mapping: dict) -> None:
        for key, value in mapping.items():
            if key == PARAMS_KEY:
                if not node_path:
                    raise ParamsFileError(
                        f"--params-file {path}: '{PARAMS_KEY}' needs a node name above it"
                    )
                node = _join(node_path)
                if value is None or value is NO_VALUE:
                    continue
                if not isinstance(value, dict):
                    raise ParamsFileError(
                        f"--params-file {path}: node {node}: '{PARAMS_KEY}' must be a mapping "
                        f"of parameter names to values, got {_type_name(value)}"
                    )
                flat: dict[str, Any] = {}
                _flatten("", value, flat)
                for name, item in flat.items():
                    where = f"--params-file {path}: node {node}: parameter '{name}'"
                    result.set(node, name, check_value(item, where), f"--params-file {path}")
            elif isinstance(value, dict):
                walk([*node_path, key], value)
            else:
                node = _join([*node_path, key])
                raise ParamsFileError(
                    f"--params-file {path}: '{node}' has a value before '{PARAMS_KEY}'; "
                    f"expected '{key}: {{{PARAMS_KEY}: {{...}}}}'"
                )

    walk([], data)
    return result
