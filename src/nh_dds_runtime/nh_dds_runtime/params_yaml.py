"""Parameter values from YAML, typed the way rcl_yaml_param_parser types them.

The one params reader of the project: nodes (``--params-file``, ``-p``), the graph
runner, the in-process simulator and the offline re-run all read parameters here.

rcl (``parse.c: get_value``) types a scalar as: a string if quoted or tagged
``!!str``; else a bool if it is one of ``y Y yes Yes YES true True TRUE on On ON``
(``n ... off`` for false); else an int if ``strtoll(s, &end, 0)`` consumes all of it
without ERANGE (``10``, ``0x10`` = 16, ``010`` = 8, ``-0x10``); else a double if
``strtod`` does (``1e-3``, ``.5``, ``1.``, ``09`` = 9.0, ``inf``, ``nan``, ``.inf``,
hex floats ``0x1p3``; an overflow or underflow such as ``1e400`` or ``1e-310`` sets
ERANGE and stays a string); else a string (``1_000``, ``0b101``, ``~``, ``null``).
Other tags (``!!float 5``) are ignored: the text decides. Keys stay strings (a
parameter called ``y`` is not the boolean true). PyYAML's YAML 1.1 defaults differ
(``1e3`` a str, ``1_000`` an int, ``~`` None), hence a dedicated loader built on
``yaml.SafeLoader`` (no tag can construct a Python object).

As rcl: an empty value (``dt:``) is an error ("no value"); arrays must be
homogeneous. Stricter than rcl (libyaml does not check it; YAML requires unique
keys): a key given twice in one mapping is an error naming the key and both lines.
Errors are one line: ``ParamsFileError`` names the file, line and parameter.
"""

from __future__ import annotations

import math
import re
import sys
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
    "load_yaml_text",
    "parse_param_value",
    "pattern_matches",
    "rcl_scalar",
    "read_params_document",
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
# strtoll(s, &end, 0): optional space and sign, then hex, octal or decimal digits.
_INT = re.compile(r"^[ \t\n\v\f\r]*[+-]?(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)$")
# strtod: decimal or hex floating point, inf/infinity, nan/nan(chars) (case-insensitive).
_DEC = re.compile(r"^[ \t\n\v\f\r]*[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
_HEX = re.compile(r"^[ \t\n\v\f\r]*[+-]?0[xX]([0-9a-fA-F]+\.?[0-9a-fA-F]*|\.[0-9a-fA-F]+)"
                  r"([pP][+-]?\d+)?$")
_NONFINITE = re.compile(r"^[ \t\n\v\f\r]*([+-]?)(inf|infinity|nan(\([0-9A-Za-z_]*\))?)$",
                        re.IGNORECASE)
_SPECIAL = {".nan": math.nan, ".NaN": math.nan, ".NAN": math.nan}
for _s in (".inf", ".Inf", ".INF"):
    _SPECIAL[_s] = math.inf
    _SPECIAL["+" + _s] = math.inf
    _SPECIAL["-" + _s] = -math.inf


def _strtoll(text: str) -> int | None:
    if not _INT.match(text):
        return None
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
    return value if -(2**63) <= value < 2**63 else None  # else ERANGE


def _strtod(text: str) -> float | None:
    special = _NONFINITE.match(text)
    if special:
        value = math.nan if special.group(2).lower().startswith("nan") else math.inf
        return -value if special.group(1) == "-" else value
    body = text.strip()
    if _DEC.match(text):
        value = float(body)
        mantissa = re.split(r"[eE]", body)[0]
    elif _HEX.match(text):
        sign = -1.0 if body.startswith("-") else 1.0
        hexpart = body.lstrip("+-")
        try:
            value = sign * float.fromhex(hexpart if "p" in hexpart.lower() else hexpart + "p0")
        except OverflowError:
            return None
        mantissa = re.split(r"[pP]", hexpart[2:])[0]
    else:
        return None
    if math.isinf(value):
        return None  # overflow: ERANGE
    nonzero = any(c not in "0.+-xX" for c in mantissa)
    if nonzero and abs(value) < sys.float_info.min:
        return None  # underflow (zero or subnormal result): ERANGE
    return value


def rcl_scalar(text: str) -> Any:
    """Type an unquoted, untagged YAML scalar like rcl's ``get_value``."""
    if text == "":
        return NO_VALUE
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    value = _strtoll(text)
    if value is not None:
        return value
    if text in _SPECIAL:
        return _SPECIAL[text]
    number = _strtod(text)
    if number is not None:
        return number
    return text


class _RclLoader(yaml.SafeLoader):
    """SafeLoader with rcl's scalar typing, string keys and unique keys."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[str, int] = {}
        for key_node, _ in node.value:
            if isinstance(key_node, yaml.ScalarNode) and key_node.value != "<<":
                line = key_node.start_mark.line + 1
                if key_node.value in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key '{key_node.value}' is given twice (lines "
                        f"{seen[key_node.value]} and {line}); YAML keys must be unique",
                        key_node.start_mark)
                seen[key_node.value] = line
        self.flatten_mapping(node)
        mapping: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                raise yaml.constructor.ConstructorError(
                    None, None, "mapping keys must be plain strings", key_node.start_mark
                )
            mapping[str(key_node.value)] = self.construct_object(value_node, deep=deep)
        return mapping


def _typed(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> Any:
    """rcl: a quoted scalar is a string; otherwise the text decides (tags but !!str ignored)."""
    text = loader.construct_scalar(node)
    return text if node.style in ("'", '"') else rcl_scalar(text)


_PLAIN_TAG = "tag:nh-dds-runtime,2024:rcl-plain"
_RclLoader.yaml_implicit_resolvers = {}
_RclLoader.add_implicit_resolver(_PLAIN_TAG, re.compile(r".*", re.DOTALL), None)
_RclLoader.add_constructor(_PLAIN_TAG, _typed)
for _tag in ("null", "bool", "int", "float", "timestamp"):
    _RclLoader.add_constructor(f"tag:yaml.org,2002:{_tag}", _typed)


def yaml_error_line(exc: yaml.YAMLError) -> str:
    """A YAML error in one line: ``line L, column C: problem (context)``."""
    if isinstance(exc, yaml.MarkedYAMLError):
        mark = exc.problem_mark or exc.context_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        context = f" ({exc.context})" if exc.context else ""
        return f"{where}{exc.problem}{context}"
    return " ".join(str(exc).split())


def _load(text: str) -> Any:
    return yaml.load(text, Loader=_RclLoader)  # noqa: S506 - SafeLoader subclass


def load_yaml_text(text: str, where: str) -> Any:
    """Any YAML document with rcl's scalar typing (one-line ``ParamsFileError``)."""
    try:
        return _load(text)
    except yaml.YAMLError as exc:
        raise ParamsFileError(f"{where}: YAML error at {yaml_error_line(exc)}") from None


def _type_name(v: Any) -> str:
    return type(v).__name__


def check_value(value: Any, where: str) -> Any:
    """Accept bool/int/float/str or a homogeneous list of one of them (rcl's types)."""
    if value is NO_VALUE or value is None:
        raise ParamsFileError(f"{where} has no value; give it a value or remove it")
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
        raise ParamsFileError(
            f"{where}: value {text!r} is not valid YAML: {yaml_error_line(exc)}") from None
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
        # Each params file read into this table: its path and the node patterns it has
        # (an empty list: the file has no parameters at all).
        self.files: list[tuple[str, list[str]]] = []

    def set(self, node_pattern: str, name: str, value: Any, origin: str) -> None:
        if not node_pattern.startswith("/"):
            node_pattern = "/" + node_pattern
        self._nodes.setdefault(node_pattern, OrderedDict())[name] = ParamOverride(value, origin)

    def merge(self, other: ParamOverrides) -> None:
        for pattern, params in other._nodes.items():
            for name, override in params.items():
                self.set(pattern, name, override.value, override.origin)
        self.files.extend(other.files)

    def entries(self) -> list[tuple[str, str, ParamOverride]]:
        """(node pattern, parameter, override) for every entry, in table order."""
        return [(pattern, name, o) for pattern, params in self._nodes.items()
                for name, o in params.items()]

    def patterns(self) -> list[str]:
        return list(self._nodes)

    def for_node(self, node_fqn: str) -> dict[str, ParamOverride]:
        """Overrides that apply to ``node_fqn`` (``/*`` = one name level, ``/**`` = any)."""
        out: dict[str, ParamOverride] = {}
        for pattern, params in self._nodes.items():
            if pattern_matches(pattern, node_fqn):
                out.update(params)
        return out

    def __bool__(self) -> bool:
        return bool(self._nodes)


def pattern_matches(pattern: str, node_fqn: str) -> bool:
    """rcl's node-name patterns: ``/*`` = one name level, ``/**`` = any number of them."""
    regex = re.escape(pattern).replace(r"/\*", r"(/\w+)").replace(r"\*", "*")
    return re.fullmatch(regex, node_fqn) is not None


def _flatten(prefix: str, value: Any, out: dict[str, Any]) -> None:
    if isinstance(value, dict):
        for key, sub in value.items():
            _flatten(f"{prefix}.{key}" if prefix else key, sub, out)
    else:
        out[prefix] = value


def _join(path: list[str]) -> str:
    joined = "/".join(p.strip("/") for p in path if p.strip("/"))
    return "/" + joined


def read_params_document(path: str | Path) -> dict[str, Any]:
    """A parameter file as rcl reads it: the nested document with rcl-typed values (every
    value checked as :func:`load_params_file` checks it); {} for an empty file."""
    file = Path(path)
    if not file.is_file():
        raise ParamsFileError(f"--params-file {path}: file not found")
    try:
        data = _load(file.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        kind = "YAML error" if isinstance(exc, yaml.constructor.ConstructorError) else (
            "YAML syntax error")
        raise ParamsFileError(f"--params-file {path}: {kind} at {yaml_error_line(exc)}") from None
    except UnicodeDecodeError as exc:
        raise ParamsFileError(f"--params-file {path}: not UTF-8 text ({exc.reason})") from None
    if data is None or data is NO_VALUE:
        return {}
    if not isinstance(data, dict):
        raise ParamsFileError(
            f"--params-file {path}: top level must map node names to "
            f"{{{PARAMS_KEY}: ...}}, got {_type_name(data)}"
        )
    _sections(path, data)  # validates
    return data


def _sections(path: str | Path, data: dict) -> list[tuple[str, dict[str, Any]]]:
    """(node pattern, flat parameters) per ``ros__parameters`` section, validated."""
    out: list[tuple[str, dict[str, Any]]] = []

    def walk(node_path: list[str], mapping: dict) -> None:
        for key, value in mapping.items():
            if key == PARAMS_KEY:
                if not node_path:
                    raise ParamsFileError(
                        f"--params-file {path}: '{PARAMS_KEY}' needs a node name above it"
                    )
                node = _join(node_path)
                if value is None or value is NO_VALUE:
                    out.append((node, {}))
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
                    flat[name] = check_value(item, where)
                out.append((node, flat))
            elif isinstance(value, dict):
                walk([*node_path, key], value)
            else:
                node = _join([*node_path, key])
                raise ParamsFileError(
                    f"--params-file {path}: '{node}' has a value before '{PARAMS_KEY}'; "
                    f"expected '{key}: {{{PARAMS_KEY}: {{...}}}}'"
                )

    walk([], data)
    return out


def load_params_file(path: str | Path, overrides: ParamOverrides | None = None) -> ParamOverrides:
    """Read a ROS 2 parameter file (``node:`` -> ``ros__parameters:`` -> values)."""
    data = read_params_document(path)
    result = overrides if overrides is not None else ParamOverrides()
    sections = _sections(path, data) if data else []
    for node, flat in sections:
        for name, value in flat.items():
            result.set(node, name, value, f"--params-file {path}")
    result.files.append((str(path), [node for node, flat in sections if flat]))
    return result
