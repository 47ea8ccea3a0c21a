"""REP-2011 type descriptions and RIHS01 type hashes, as rosidl generates them.

A type description is the type's own field list plus every type it references
(sorted by name); the hash is the SHA-256 of its JSON form without default values
(``rosidl_generator_type_description``). Jazzy puts the hash in every endpoint's
USER_DATA (``ros2 topic info -v`` shows it), and ``~/get_type_description`` serves
the description itself.

Field type ids follow what rosidl produces from ``.msg``/``.srv`` files, which is not
always what the ``.msg`` spelling suggests: rosidl_adapter turns ``char`` into
``uint8`` before anything is generated, so a ``char`` field is ``FIELD_TYPE_UINT8``
(3); ``FIELD_TYPE_CHAR`` (13) only comes from IDL ``char``, which no ``.msg`` yields.
(rmw_dds_common/msg/Gid is ``char[16]``: hashed with 13 its ros_discovery_info hash
would differ from every real node's.)

A service ``pkg/srv/Foo`` is described as rosidl does: a structure with
``request_message``, ``response_message`` and ``event_message`` fields.
"""

from __future__ import annotations

import hashlib
import json
import threading
from typing import Any

from rosbags.interfaces import Nodetype

from .definitions import (
    SERVICE_SUFFIXES,
    defaults,
    definition_text,
    fielddefs,
    service_parts,
    source_text,
)

__all__ = ["FIELD_TYPE_IDS", "type_description", "type_hash", "type_sources"]

#: type_description_interfaces/msg/FieldType ids of the .msg base types.
FIELD_TYPE_IDS = {
    "int8": 2, "uint8": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7, "int64": 8,
    "uint64": 9, "float32": 10, "float64": 11, "float128": 12,
    "char": 3,  # rosidl: .msg char is uint8 (see the module docstring)
    "bool": 15, "byte": 16, "string": 17, "wstring": 18,
}
FIELD_TYPE_NESTED = 1
FIELD_TYPE_BOUNDED = {"string": 21, "wstring": 22}
# id offsets of arrays, bounded and unbounded sequences of a base type
ARRAY, BOUNDED_SEQUENCE, UNBOUNDED_SEQUENCE = 48, 96, 144

_lock = threading.Lock()
_descriptions: dict[str, dict[str, Any]] = {}
_hashes: dict[str, str] = {}


def _field_type(desc: tuple) -> dict[str, Any]:
    kind, spec = desc
    offset = capacity = 0
    if kind == Nodetype.ARRAY:
        (kind, spec), capacity, offset = spec[0], spec[1], ARRAY
    elif kind == Nodetype.SEQUENCE:
        bound = spec[1]
        (kind, spec) = spec[0]
        offset, capacity = (BOUNDED_SEQUENCE, bound) if bound else (UNBOUNDED_SEQUENCE, 0)
    if kind == Nodetype.NAME:
        return {"type_id": offset + FIELD_TYPE_NESTED, "capacity": capacity,
                "string_capacity": 0, "nested_type_name": spec}
    base, string_bound = spec
    type_id = FIELD_TYPE_BOUNDED[base] if string_bound else FIELD_TYPE_IDS[base]
    return {"type_id": offset + type_id, "capacity": capacity,
            "string_capacity": string_bound or 0, "nested_type_name": ""}


def _default_text(value: Any, desc: tuple) -> str:
    """rosidl writes defaults in Python's spelling of the field's type: ``1.0`` for a
    float64 written ``1``, ``-2``, ``True``."""
    if value is None:
        return ""
    kind, spec = desc
    base = spec[0][1][0] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) else spec[0]
    cast = float if base in ("float32", "float64") else None
    if cast is not None:
        value = [cast(v) for v in value] if isinstance(value, list) else cast(value)
    return str(value)


def _individual(name: str) -> dict[str, Any]:
    """IndividualTypeDescription of one structure, or of a service's three-field root."""
    if name.count("/") == 2 and name.split("/")[1] == "srv" and not name.endswith(
            SERVICE_SUFFIXES):
        parts = service_parts(name)
        return {"type_name": name, "fields": [
            {"name": field, "type": _field_type((Nodetype.NAME, part)), "default_value": ""}
            for field, part in zip(("request_message", "response_message", "event_message"),
                                   parts, strict=True)]}
    given = defaults(name)
    return {"type_name": name, "fields": [
        {"name": fname, "type": _field_type(desc),
         "default_value": _default_text(given.get(fname), desc)}
        for fname, desc in fielddefs(name)[1]]}


def type_description(name: str) -> dict[str, Any]:
    """``{"type_description": ..., "referenced_type_descriptions": [...]}`` (the layout of
    type_description_interfaces/msg/TypeDescription and of rosidl's ``<Type>.json``)."""
    with _lock:
        cached = _descriptions.get(name)
    if cached is not None:
        return cached
    root = _individual(name)
    referenced: dict[str, dict[str, Any]] = {}
    pending = [f["type"]["nested_type_name"] for f in root["fields"]]
    while pending:
        ref = pending.pop()
        if not ref or ref in referenced or ref == name:
            continue
        referenced[ref] = _individual(ref)
        pending.extend(f["type"]["nested_type_name"] for f in referenced[ref]["fields"])
    description = {"type_description": root,
                   "referenced_type_descriptions": [referenced[k] for k in sorted(referenced)]}
    with _lock:
        _descriptions[name] = description
    return description


def type_hash(name: str) -> str:
    """``RIHS01_<sha256 hex>`` of a message, service or service structure."""
    with _lock:
        cached = _hashes.get(name)
    if cached is not None:
        return cached
    description = type_description(name)
    hashable = {key: ([_without_defaults(t) for t in value] if isinstance(value, list)
                      else _without_defaults(value)) for key, value in description.items()}
    # json.dumps' defaults are rosidl's: separators ', ' and ': ', ASCII only, key order kept
    digest = hashlib.sha256(json.dumps(hashable).encode("utf-8")).hexdigest()
    value = f"RIHS01_{digest}"
    with _lock:
        _hashes[name] = value
    return value


def _without_defaults(individual: dict[str, Any]) -> dict[str, Any]:
    return {"type_name": individual["type_name"],
            "fields": [{"name": f["name"], "type": f["type"]} for f in individual["fields"]]}


def type_sources(name: str) -> list[tuple[str, str, str]]:
    """(type name, encoding, text) of the type and every type it references, as rcl
    answers ``include_type_sources``: ``msg``/``srv`` files, ``implicit`` (empty) for a
    service's structures. Standard messages are the typestore's regenerated text
    (rosbags keeps no comments), files are verbatim."""
    description = type_description(name)
    out = []
    for d in (description["type_description"], *description["referenced_type_descriptions"]):
        tname = d["type_name"]
        kind = tname.split("/")[1]
        if kind == "srv" and tname.endswith(SERVICE_SUFFIXES):
            out.append((tname, "implicit", ""))
        elif kind == "srv":
            request = service_parts(tname)[0]
            response = request[: -len("_Request")] + "_Response"
            out.append((tname, "srv", f"{source_text(request)}---{source_text(response)}"))
        else:
            out.append((tname, "msg", definition_text(tname)))
    return out
