"""Block-style YAML emitter shaped like yaml-cpp's ``YAML::Dump`` (what rosbag2 writes).

yaml-cpp layout, as seen in rosbag2-written MCAP files: two-space indents, sequences
indented under their key (``key:\\n  - item``), an empty sequence as ``[]`` on its own
line, a null as ``~``, an empty string as ``""`` and no trailing newline.  Strings that
a YAML parser would read back as something else (``true``, ``1.5``, ``~``, ``a: b``)
are double-quoted so the text parses back to the same values everywhere.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping, Sequence

import yaml

try:
    _Loader: type = yaml.CSafeLoader
except AttributeError:  # pragma: no cover - PyYAML built without libyaml
    _Loader = yaml.SafeLoader

_PLAIN = re.compile(r"[A-Za-z0-9_./][A-Za-z0-9_./+=,()@ -]*")

Node = Mapping[str, "Node"] | Sequence["Node"] | str | int | float | bool | None


def scalar(value: object) -> str:
    """One scalar in the most plain form that parses back to the same value."""
    if value is None:
        return "~"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    text = str(value)
    if _PLAIN.fullmatch(text) and not text.endswith(" ") and _reads_as_str(text):
        return text
    return json.dumps(text, ensure_ascii=False)


def _reads_as_str(text: str) -> bool:
    try:
        return yaml.load(text, Loader=_Loader) == text
    except yaml.YAMLError:
        return False


def _is_block(value: object) -> bool:
    if isinstance(value, Mapping):
        return bool(value)
    return isinstance(value, Sequence) and not isinstance(value, str | bytes)


def _lines(node: object, indent: int) -> list[str]:
    pad = " " * indent
    if isinstance(node, Mapping):
        if not node:
            return [pad + "{}"]
        out: list[str] = []
        for key, value in node.items():
            head = f"{pad}{scalar(str(key))}:"
            if _is_block(value):
                out.append(head)
                out.extend(_lines(value, indent + 2))
            else:
                out.append(f"{head} {_inline(value)}")
        return out
    if isinstance(node, Sequence) and not isinstance(node, str | bytes):
        if not node:
            return [pad + "[]"]
        out = []
        for item in node:
            if _is_block(item):
                sub = _lines(item, indent + 2)
                out.append(f"{pad}- {sub[0][indent + 2 :]}")
                out.extend(sub[1:])
            else:
                out.append(f"{pad}- {_inline(item)}")
        return out
    return [pad + scalar(node)]


def _inline(value: object) -> str:
    if isinstance(value, Mapping):
        return "{}"
    return scalar(value)


def dump(node: Node) -> str:
    """Emit ``node`` (dicts keep their order) as yaml-cpp would; no trailing newline."""
    return "\n".join(_lines(node, 0))
