"""Where interface definitions come from: field definitions of messages and services.

Standard Jazzy messages come from rosbags' Jazzy typestore. Everything else is read
from its definition file, found on ``NH_INTERFACE_PATH``, the repository's ``src/``,
``<prefix>/share`` of each ``AMENT_PREFIX_PATH`` prefix (a colcon install or a ROS
machine) and, last, ``ros_interfaces/`` beside this file: verbatim Jazzy copies of the
few interfaces the runtime itself needs without ROS (``ros_discovery_info``'s
rmw_dds_common messages, the rcl_interfaces parameter services,
``~/get_type_description``) and of those stock rclpy programs use (example_interfaces
without ``WString``, whose wstring the runtime lacks, and std_srvs).

A service ``pkg/srv/Foo`` becomes three structures, as rosidl generates them:
``pkg/srv/Foo_Request`` and ``pkg/srv/Foo_Response`` (the two halves of the .srv)
and ``pkg/srv/Foo_Event`` (``service_msgs/ServiceEventInfo info``, at most one
request, at most one response). A structure without fields gets rosidl's
``uint8 structure_needs_at_least_one_member``, on the wire and in its type hash.
"""

from __future__ import annotations

import os
import re
import threading
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

__all__ = [
    "InterfaceError",
    "defaults",
    "definition_text",
    "fielddefs",
    "interface_dirs",
    "normalize_type_name",
    "ros_type_string",
    "service_parts",
    "source_text",
    "typestore",
]

BUNDLED_DIR = Path(__file__).resolve().parent / "ros_interfaces"
SERVICE_SUFFIXES = ("_Request", "_Response", "_Event")
EMPTY_STRUCT_FIELD = ("structure_needs_at_least_one_member", (Nodetype.BASE, ("uint8", 0)))
_SEPARATOR = re.compile(r"^---[ \t]*$", re.MULTILINE)

# Field defaults of standard interfaces written in their Jazzy .msg files; the rosbags
# typestore drops them (rosidl's type descriptions and rclpy's constructors have them).
_STANDARD_DEFAULTS: dict[str, dict[str, Any]] = {
    "geometry_msgs/msg/Quaternion": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
    "sensor_msgs/msg/NavSatStatus": {"status": -2},
    "rcl_interfaces/msg/ParameterDescriptor": {"read_only": False, "dynamic_typing": False},
    "type_description_interfaces/msg/FieldType": {"type_id": 0},
}


class InterfaceError(ImportError):
    """An interface cannot be found or its definition is inconsistent."""


@dataclass(frozen=True)
class _FileDef:
    """A structure read from a definition file (a .msg, or one half of a .srv)."""

    name: str
    path: Path
    text: str


_lock = threading.RLock()
_store: Typestore | None = None
_file_defs: dict[str, _FileDef] = {}


def interface_dirs() -> list[Path]:
    """Directories holding ``<pkg>/msg/*.msg`` and ``<pkg>/srv/*.srv``, searched in order."""
    env = os.environ
    dirs = [Path(p) for p in env.get("NH_INTERFACE_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(__file__).resolve().parents[2])
    dirs.extend(Path(p) / "share" for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p)
    dirs.append(BUNDLED_DIR)
    unique: list[Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def normalize_type_name(name: str) -> str:
    """``pkg/msg/Type``, ``pkg/Type`` or ``pkg.msg.Type`` -> ``pkg/msg/Type``; the
    structures of a service are ``pkg/srv/Foo_Request`` (``_Response``, ``_Event``)."""
    parts = re.split(r"[/.]", name.strip())
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    ok = len(parts) == 3 and all(parts) and (
        parts[1] == "msg" or (parts[1] == "srv" and parts[2].endswith(SERVICE_SUFFIXES)))
    if not ok:
        raise InterfaceError(f"'{name}' is not a message type name (expected pkg/msg/Type or "
                             "pkg/srv/Type_Request / _Response)")
    return "/".join(parts)


def service_parts(name: str) -> tuple[str, str, str]:
    """``pkg/srv/Foo`` -> its request, response and event structure names (loaded)."""
    parts = re.split(r"[/.]", name.strip())
    if len(parts) != 3 or parts[1] != "srv" or not all(parts):
        raise InterfaceError(f"'{name}' is not a service type name (expected pkg/srv/Type)")
    base = "/".join(parts)
    names = tuple(base + suffix for suffix in SERVICE_SUFFIXES)
    fielddefs(names[0])  # loads the .srv (all three structures)
    return names  # type: ignore[return-value]


def typestore() -> Typestore:
    """The shared rosbags typestore: Jazzy standard types plus the loaded file types."""
    global _store
    with _lock:
        if _store is None:
            _store = get_typestore(Stores.ROS2_JAZZY)
        return _store


def fielddefs(name: str) -> tuple[list, list]:
    """(constants, fields) of a structure, loading it (and what it uses) on first use."""
    store = typestore()
    with _lock:
        if name not in store.fielddefs:
            _load_closure(name)
        consts, fields = store.fielddefs[name]
    return consts, (fields or [EMPTY_STRUCT_FIELD])


def source_text(name: str) -> str | None:
    """The definition file text of a structure read from a file (one half of a .srv for
    a service structure), or None for a typestore (standard) type."""
    with _lock:
        fdef = _file_defs.get(name)
    return None if fdef is None else fdef.text


def defaults(name: str) -> dict[str, Any]:
    """Field default values written in the definition (``float64 w 1``, ``bool x true``)."""
    text = source_text(name)
    if text is None:
        return dict(_STANDARD_DEFAULTS.get(name, {}))
    return _parse_default_values(text)


def ros_type_string(desc: tuple) -> str:
    """The .msg spelling of a field type (``float64[]``, ``std_msgs/Header``, ...)."""
    kind, spec = desc
    if kind == Nodetype.BASE:
        base, bound = spec
        return f"{base}<={bound}" if bound else base
    if kind == Nodetype.NAME:
        return spec.replace("/msg/", "/")
    inner = ros_type_string(spec[0])
    if kind == Nodetype.ARRAY:
        return f"{inner}[{spec[1]}]"
    return f"{inner}[<={spec[1]}]" if spec[1] else f"{inner}[]"


def definition_text(name: str | type) -> str:
    """The .msg text of one type (a name, or a message class): its definition file
    verbatim (one half of the .srv for a service structure), else regenerated from the
    typestore (with the default values rosbags drops restored).

    Recording assembles rosbag2's concatenated schema from these texts
    (nh_bag.message_definition); the runtime itself needs no schema.
    """
    name = name._TYPE_NAME if isinstance(name, type) else normalize_type_name(str(name))
    fielddefs(name)  # loaded (an unknown type raises here)
    text = source_text(name)
    if text is not None:
        return text
    consts, fields = typestore().fielddefs[name]  # as rosbags has it: no filler field
    given = defaults(name)
    lines = [f"{ctype} {cname}={cvalue}" for cname, ctype, cvalue in consts]
    for fname, desc in fields:
        line = f"{ros_type_string(desc)} {fname}"
        if fname in given:
            line += f" {given[fname]}"
        lines.append(line)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- loading


def _find_file(name: str) -> Path | None:
    pkg, kind, typ = name.split("/")
    if kind == "srv":
        typ = typ[: typ.rindex("_")]
    for d in interface_dirs():
        candidate = d / pkg / kind / f"{typ}.{kind}"
        if candidate.is_file():
            return candidate
    return None


def _unknown(name: str, needed_by: str | None) -> InterfaceError:
    pkg, kind, typ = name.split("/")
    if kind == "srv":
        typ = typ[: typ.rindex("_")]
    where = f" (needed by {needed_by})" if needed_by else ""
    return InterfaceError(
        f"unknown {'service' if kind == 'srv' else 'message'} type "
        f"'{pkg}/{kind}/{typ}'{where}: not a ROS 2 Jazzy standard interface and no "
        f"{pkg}/{kind}/{typ}.{kind} under {[str(d) for d in interface_dirs()]} "
        "(set NH_INTERFACE_PATH)")


def _parse(text: str, name: str, path: Path) -> tuple:
    """Field definitions of one structure; a service half is parsed as a message of the
    same package (so ``Parameter`` resolves to ``pkg/msg/Parameter``) and renamed."""
    pkg, _, typ = name.split("/")
    as_msg = f"{pkg}/msg/{typ}"
    try:
        return get_types_from_msg(text, as_msg)[as_msg]
    except Exception as exc:  # rosbags raises its own parse errors
        raise InterfaceError(f"{path}: cannot parse {name}: {exc}") from exc


def _structures(name: str, path: Path) -> dict[str, tuple[str | None, tuple]]:
    """name -> (definition text, fielddefs) of every structure the file defines (no text
    for a service's event, which rosidl synthesizes)."""
    text = path.read_text(encoding="utf-8")
    if name.split("/")[1] == "msg":
        return {name: (text, _parse(text, name, path))}
    halves = _SEPARATOR.split(text)
    if len(halves) != 2:
        raise InterfaceError(
            f"{path}: a .srv needs exactly one '---' line, found {len(halves) - 1}")
    base = name[: name.rindex("_")]
    request, response = (base + "_Request", halves[0]), (base + "_Response", halves[1])
    out = {n: (t, _parse(t, n, path)) for n, t in (request, response)}
    event = ([], [
        ("info", (Nodetype.NAME, "service_msgs/msg/ServiceEventInfo")),
        ("request", (Nodetype.SEQUENCE, ((Nodetype.NAME, request[0]), 1))),
        ("response", (Nodetype.SEQUENCE, ((Nodetype.NAME, response[0]), 1))),
    ])
    out[base + "_Event"] = (None, event)
    return out


def _load_closure(name: str, needed_by: str | None = None) -> None:
    """Read ``name``'s file and register its structures and everything they use."""
    store = typestore()
    path = _find_file(name)
    if path is None:
        raise _unknown(name, needed_by)
    structures = _structures(name, path)
    for sname, (text, _) in structures.items():
        if text is not None:
            _file_defs[sname] = _FileDef(sname, path, text)
    try:
        for sname, (_, (_, fields)) in structures.items():
            for field_name, desc in fields:
                for ref in _referenced_types(desc):
                    if ref.rsplit("/", 1)[-1] == "wstring":
                        raise InterfaceError(
                            f"{path}: field '{field_name}' of {sname} uses wstring, which this "
                            "runtime does not support")
                    if ref in store.fielddefs or ref in structures or ref in _file_defs:
                        continue
                    if _find_file(ref) is None:
                        raise InterfaceError(
                            f"{path}: field '{field_name}' of {sname} has unknown type "
                            f"'{ref.replace('/msg/', '/')}': it is not a ROS 2 Jazzy standard "
                            f"interface and no {ref.split('/')[0]}/msg/{ref.split('/')[2]}.msg "
                            f"was found under {[str(d) for d in interface_dirs()]} "
                            "(set NH_INTERFACE_PATH)")
                    _load_closure(ref, needed_by=sname)
    except InterfaceError:
        for sname in structures:
            _file_defs.pop(sname, None)
        raise
    store.register({sname: defs for sname, (_, defs) in structures.items()})


def _referenced_types(desc: tuple) -> Iterable[str]:
    kind, spec = desc
    if kind == Nodetype.NAME:
        yield spec
    elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        yield from _referenced_types(spec[0])


def _parse_default_values(text: str) -> dict[str, Any]:
    """Default values written in a definition (``float64 w 1``); rosbags' parser drops them."""
    import yaml

    out: dict[str, Any] = {}
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].strip()
        if re.match(r"^\S+\s+\w+\s*=", line):
            continue  # constant
        parts = line.split(None, 2)
        if len(parts) == 3:
            value = parts[2].strip()
            if parts[0].startswith("string") and not value.startswith(("'", '"')):
                out[parts[1]] = value
            else:
                out[parts[1]] = yaml.safe_load(value)
    return out
