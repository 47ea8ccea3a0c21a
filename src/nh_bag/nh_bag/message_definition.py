"""rosbag2's concatenated ``ros2msg`` schema text, both ways.

Writing follows rosbag2_cpp ``local_message_definition_source.cpp`` (Jazzy):

* the root type's ``.msg`` text first;
* dependencies are the non-primitive field types found in a text (the type as written,
  ``pkg/Type``, or ``<own package>/Type`` when unqualified), kept in a sorted set;
* depth-first: after a text, each not-yet-seen dependency in sorted order adds ``"\\n"``,
  a line of 80 ``=``, ``MSG: <dependency as written>`` and, recursively, its own text.

rosbag2 copies the installed ``.msg`` files (comments included).  Pass those texts in
``sources`` to reproduce it byte for byte; otherwise a type's text is generated from the
rosbags typestore (fields, constants, bounds; comments and default values are not kept
by the typestore).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping

# rosbags is imported where a typestore is used, so writing from installed .msg texts
# (the recorder on real rclpy) does not need it.

DELIMITER = "=" * 80
MAX_DEPTH = 50  # ROSBAG2_CPP_LOCAL_MESSAGE_DEFINITION_SOURCE_MAX_RECURSION_DEPTH
PRIMITIVES = frozenset(
    {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string",
    }
)
# Same pattern as rosbag2's MSG_FIELD_TYPE_REGEX: a line's first word, optional [..].
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_TYPENAME = re.compile(r"^([a-zA-Z0-9_]+)/(?:(msg|srv|action)/)?([a-zA-Z0-9_]+)$")
_BLOCK_HEAD = re.compile(r"^(MSG|IDL): (\S+)$")


def normalize(name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` -> ``pkg/msg/Type`` (``srv``/``action`` are kept)."""
    match = _TYPENAME.match(name)
    if not match:
        raise ValueError(f"type name {name!r} is not pkg/Type or pkg/msg/Type")
    return f"{match[1]}/{match[2] or 'msg'}/{match[3]}"


def denormalize(name: str) -> str:
    """``pkg/msg/Type`` -> ``pkg/Type`` (how .msg files write field types)."""
    match = _TYPENAME.match(name)
    if not match:
        raise ValueError(f"type name {name!r} is not pkg/Type or pkg/msg/Type")
    return f"{match[1]}/{match[3]}"


def msg_dependencies(text: str, package: str) -> set[str]:
    """Field types a .msg text depends on, as rosbag2 finds them (names as written)."""
    deps: set[str] = set()
    for match in _FIELD_TYPE.finditer(text):
        typ = match[1]
        if typ in PRIMITIVES:
            continue
        deps.add(typ if "/" in typ else f"{package}/{typ}")
    return deps


def _type_text(desc: tuple) -> str:
    from rosbags.interfaces import Nodetype

    kind, arg = desc
    if kind == Nodetype.BASE:
        name, bound = arg
        return f"string<={bound}" if name == "string" and bound else name
    if kind == Nodetype.NAME:
        return denormalize(arg)
    sub, count = arg
    if kind == Nodetype.ARRAY:
        return f"{_type_text(sub)}[{count}]"
    return f"{_type_text(sub)}[<={count}]" if count else f"{_type_text(sub)}[]"


def _const_text(typ: str, value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if typ == "string":
        text = str(value)
        return f'"{text}"' if '"' not in text else f"'{text}'"
    return repr(value) if isinstance(value, float) else str(value)


def generated_msg_text(typename: str, typestore: object) -> str:
    """A ``.msg`` text for ``typename`` rebuilt from ``typestore.fielddefs``."""
    full = normalize(typename)
    fielddefs = typestore.fielddefs  # type: ignore[attr-defined]
    if full not in fielddefs:
        raise KeyError(f"type {full!r} is not in the typestore")
    consts, fields = fielddefs[full]
    lines = [f"{typ} {name}={_const_text(typ, value)}" for name, typ, value in consts]
    lines += [
        f"{_type_text(desc)} {name}"
        for name, desc in fields
        if name != "structure_needs_at_least_one_member"
    ]
    return "".join(line + "\n" for line in lines)


def message_definition_text(
    typename: str,
    typestore: object,
    sources: Mapping[str, str] | Callable[[str], str | None] | None = None,
) -> str:
    """The rosbag2-style ``ros2msg`` schema for ``typename`` (``pkg/msg/Type``).

    ``sources`` maps ``pkg/msg/Type`` to original ``.msg`` text (a mapping, or a
    function returning the text or None, e.g. ``ament_msg_text``); other types are
    generated from ``typestore`` (None: every text must come from ``sources``).
    """
    if callable(sources):
        lookup = sources
    else:
        srcs = {normalize(k): v for k, v in (sources or {}).items()}
        lookup = srcs.get
    seen: set[str] = set()

    def text_of(name: str) -> str:
        full = normalize(name)
        text = lookup(full)
        if text is not None:
            return text
        if typestore is None:
            raise KeyError(f"no .msg definition of {full} found (and no typestore given)")
        return generated_msg_text(full, typestore)

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise RecursionError(f"max recursion depth resolving definition of {typename}")
        text = text_of(name)
        out = [text]
        package = normalize(name).split("/")[0]
        for dep in sorted(msg_dependencies(text, package)):
            if dep in seen:
                continue
            seen.add(dep)
            out.append(f"\n{DELIMITER}\nMSG: {dep}\n")
            out.append(append(dep, depth - 1))
        return "".join(out)

    return append(typename, MAX_DEPTH)


def split_message_definition(text: str, root: str) -> list[tuple[str, str, str]]:
    """Split a concatenated schema into ``(pkg/msg/Type, format, text)`` blocks.

    The root block (before the first delimiter) is named ``root``; ``format`` is
    ``msg`` or ``idl``.
    """
    blocks: list[tuple[str, str, list[str]]] = [(normalize(root), "msg", [])]
    lines = text.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        head = _BLOCK_HEAD.match(lines[i + 1]) if i + 1 < len(lines) else None
        if line == DELIMITER and head:
            name = head[2]
            blocks.append((normalize(name) if head[1] == "MSG" else name, head[1].lower(), []))
            i += 2
            continue
        blocks[-1][2].append(line)
        i += 1
    out = []
    for name, fmt, body in blocks:
        block = "\n".join(body)
        # An empty block is an empty message, unless another block defines that name
        # (rosbag2's IDL layout starts with a delimiter; SRV fallbacks leave an empty MSG).
        if block.strip() or sum(1 for other in blocks if other[0] == name) == 1:
            out.append((name, fmt, block))
    return out


def types_from_schema(schema_name: str, encoding: str, text: str) -> dict:
    """rosbags parse trees for every type defined in one MCAP schema."""
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    if encoding not in ("ros2msg", "ros2idl"):
        raise ValueError(f"schema encoding {encoding!r} is not ros2msg or ros2idl")
    types: dict = {}
    for name, fmt, block in split_message_definition(text, schema_name):
        if fmt == "idl" or encoding == "ros2idl":
            parsed = get_types_from_idl(block)
        else:
            parsed = get_types_from_msg(block, name)
        for key, value in parsed.items():
            types.setdefault(key, value)
    return types


def register_schema_types(
    typestore: object, schema_name: str, encoding: str, text: str
) -> tuple[list[str], list[str]]:
    """Register the schema's types that ``typestore`` lacks.

    Returns ``(registered, conflicting)``: the names added, and the names the store already
    has with different fields (the store's definition is kept for those).
    """
    known = typestore.fielddefs  # type: ignore[attr-defined]
    parsed = types_from_schema(schema_name, encoding, text)
    missing = {k: v for k, v in parsed.items() if k not in known}
    conflicting = sorted(
        k for k, v in parsed.items() if k in known and _fields(known[k]) != _fields(v)
    )
    if missing:
        typestore.register(missing)  # type: ignore[attr-defined]
    return sorted(missing), conflicting


def _fields(definition: tuple) -> list[tuple[str, object]]:
    return [(name.lower(), desc) for name, desc in definition[1]]


def ament_msg_text(typename: str) -> str | None:
    """The installed ``.msg`` text of a type, found as rosbag2's
    LocalMessageDefinitionSource finds it: ``<prefix>/share/<pkg>/msg/<Type>.msg`` of the
    first ``AMENT_PREFIX_PATH`` prefix that registers ``pkg`` in its ament index."""
    import os
    from pathlib import Path

    pkg, kind, name = normalize(typename).split("/")
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        root = Path(prefix) / "share"
        if (root / "ament_index" / "resource_index" / "packages" / pkg).exists():
            path = root / pkg / kind / f"{name}.msg"
            return path.read_text() if path.is_file() else None
    return None
