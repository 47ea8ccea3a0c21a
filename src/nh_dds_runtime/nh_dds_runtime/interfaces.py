"""ROS 2 message classes generated at runtime from interface definitions.

No interface is written twice: standard packages come from rosbags' ROS 2 Jazzy
typestore, project packages (nh_msgs, ...) from their ``.msg`` files found on
``NH_INTERFACE_PATH`` plus the repository's ``src/`` directory.  Each message becomes a
final, keyless cyclonedds ``IdlStruct`` whose DDS type name is the one a Jazzy rmw uses
(``pkg::msg::dds_::Type_``), so the XCDR1 bytes it produces are the ROS 2 wire format.

The classes behave like rclpy's generated messages: keyword construction with
defaults, typed attribute assignment (typos raise), constants as class attributes.
Array fields are stored as Python lists; lists, tuples, numpy arrays, ``array.array``
and ``bytes`` are accepted on assignment.
"""

from __future__ import annotations

import os
import re
import struct
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl
from cyclonedds.idl._main import IdlMeta
from cyclonedds.idl._support import Endianness
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from .codec import build_codec

__all__ = [
    "InterfaceError",
    "Message",
    "import_message",
    "interface_dirs",
    "definition_text",
    "normalize_type_name",
    "type_hash",
    "typestore",
]


class InterfaceError(ImportError):
    """An interface cannot be found or its definition is inconsistent."""


# Definitions the runtime itself needs (rmw_dds_common, Jazzy); defined once, here.
_RUNTIME_INTERFACES: dict[str, str] = {
    "rmw_dds_common/msg/Gid": "char[16] data\n",
    "rmw_dds_common/msg/NodeEntitiesInfo": (
        "string<=256 node_namespace\n"
        "string<=256 node_name\n"
        "Gid[] reader_gid_seq\n"
        "Gid[] writer_gid_seq\n"
    ),
    "rmw_dds_common/msg/ParticipantEntitiesInfo": (
        "Gid gid\nNodeEntitiesInfo[] node_entities_info_seq\n"
    ),
}

# Field defaults of Jazzy standard interfaces; the rosbags typestore drops them.
_STANDARD_DEFAULTS: dict[str, dict[str, Any]] = {
    "geometry_msgs/msg/Quaternion": {"w": 1.0},
    "sensor_msgs/msg/NavSatStatus": {"status": -2},
}

_INT_RANGES: dict[str, tuple[int, int]] = {
    "int8": (-(2**7), 2**7 - 1),
    "int16": (-(2**15), 2**15 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint8": (0, 2**8 - 1),
    "uint16": (0, 2**16 - 1),
    "uint32": (0, 2**32 - 1),
    "uint64": (0, 2**64 - 1),
    "byte": (0, 255),
    "char": (0, 255),
}
_FLOATS = {"float32", "float64"}
# char is uint8 in ROS 2 (rosidl maps it to uint8 on the wire).
_IDL_PRIMITIVES: dict[str, Any] = {
    "bool": bool,
    "byte": idl.byte,
    "char": idl.uint8,
    "int8": idl.int8,
    "int16": idl.int16,
    "int32": idl.int32,
    "int64": idl.int64,
    "uint8": idl.uint8,
    "uint16": idl.uint16,
    "uint32": idl.uint32,
    "uint64": idl.uint64,
    "float32": idl.float32,
    "float64": idl.float64,
}
_NUMPY_KINDS = {"bool": "b", "float": "fiub", "int": "iub"}

_lock = threading.RLock()
_store = None
_classes: dict[str, type] = {}
_project_defs: dict[str, _ProjectDef] = {}


@dataclass(frozen=True)
class _ProjectDef:
    """A project interface parsed from its .msg file."""

    name: str
    path: Path
    text: str
    fielddefs: tuple


def interface_dirs() -> list[Path]:
    """Directories holding ``<pkg>/msg/*.msg``, searched in order.

    ``NH_INTERFACE_PATH`` entries, then the repository's ``src/`` (this file's
    ``../..``), then ``<prefix>/share`` for each ``AMENT_PREFIX_PATH`` prefix, which is
    where a colcon install puts ``nh_msgs/msg/*.msg``.
    """
    env = os.environ
    dirs = [Path(p) for p in env.get("NH_INTERFACE_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(__file__).resolve().parents[2])
    dirs.extend(Path(p) / "share" for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p)
    unique: list[Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique


def normalize_type_name(name: str) -> str:
    """Accept ``pkg/msg/Type``, ``pkg/Type`` or ``pkg.msg.Type``; return ``pkg/msg/Type``."""
    parts = re.split(r"[/.]", name.strip())
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or parts[1] != "msg" or not all(parts):
        raise InterfaceError(f"'{name}' is not a message type name (expected pkg/msg/Type)")
    return "/".join(parts)


def typestore() -> Typestore:
    """The shared rosbags typestore: Jazzy standard types plus loaded project types."""
    global _store
    with _lock:
        if _store is None:
            store = get_typestore(Stores.ROS2_JAZZY)
            for name, text in _RUNTIME_INTERFACES.items():
                store.register(get_types_from_msg(text, name))
            _store = store
        return _store


def _find_msg_file(name: str) -> Path | None:
    pkg, _, typ = name.split("/")
    for d in interface_dirs():
        candidate = d / pkg / "msg" / f"{typ}.msg"
        if candidate.is_file():
            return candidate
    return None


def _load_project_closure(name: str, needed_by: str | None = None) -> None:
    """Parse ``name`` and its dependencies from .msg files and register them."""
    store = typestore()
    if name in store.fielddefs or name in _project_defs:
        return
    path = _find_msg_file(name)
    if path is None:
        where = f" (needed by {needed_by})" if needed_by else ""
        raise InterfaceError(
            f"unknown message type '{name}'{where}: not a ROS 2 Jazzy standard interface and no "
            f"{name.split('/')[0]}/msg/{name.split('/')[2]}.msg under "
            f"{[str(d) for d in interface_dirs()]} (set NH_INTERFACE_PATH)"
        )
    text = path.read_text(encoding="utf-8")
    try:
        parsed = get_types_from_msg(text, name)
    except Exception as exc:  # rosbags raises its own parse errors
        raise InterfaceError(f"{path}: cannot parse {name}: {exc}") from exc
    fielddefs = parsed[name]
    _project_defs[name] = _ProjectDef(name, path, text, fielddefs)
    try:
        for field_name, desc in fielddefs[1]:
            for ref in _referenced_types(desc):
                if ref.rsplit("/", 1)[-1] == "wstring":
                    raise InterfaceError(
                        f"{path}: field '{field_name}' of {name} uses wstring, which this "
                        "runtime does not support"
                    )
                if ref in store.fielddefs or ref in _project_defs:
                    continue
                if _find_msg_file(ref) is None:
                    raise InterfaceError(
                        f"{path}: field '{field_name}' of {name} has unknown type "
                        f"'{ref.replace('/msg/', '/')}': it is not a ROS 2 Jazzy standard "
                        f"interface and no {ref.split('/')[0]}/msg/{ref.split('/')[2]}.msg was "
                        f"found under {[str(d) for d in interface_dirs()]} (set NH_INTERFACE_PATH)"
                    )
                _load_project_closure(ref, needed_by=name)
    except InterfaceError:
        _project_defs.pop(name, None)
        raise
    store.register({name: fielddefs})


def _referenced_types(desc: tuple) -> Iterable[str]:
    kind, spec = desc
    if kind == Nodetype.NAME:
        yield spec
    elif kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        yield from _referenced_types(spec[0])


def _fielddefs(name: str) -> tuple:
    store = typestore()
    if name not in store.fielddefs:
        _load_project_closure(name)
    return store.fielddefs[name]


# --------------------------------------------------------------------------- converters


def _scalar_converter(owner: str, field: str, base: str, bound: int) -> Callable[[Any], Any]:
    where = f"{owner}.{field}"
    if base in _FLOATS:

        def conv_float(v: Any) -> float:
            if type(v) is float:
                return v
            if isinstance(v, (int, float, np.integer, np.floating)):
                return float(v)
            raise TypeError(f"{where} must be a float, got {type(v).__name__} {v!r}")

        return conv_float
    if base == "bool":

        def conv_bool(v: Any) -> bool:
            if type(v) is bool:
                return v
            if isinstance(v, np.bool_):
                return bool(v)
            raise TypeError(f"{where} must be a bool, got {type(v).__name__} {v!r}")

        return conv_bool
    if base == "string":

        def conv_str(v: Any) -> str:
            if type(v) is not str:
                raise TypeError(f"{where} must be a str, got {type(v).__name__} {v!r}")
            if bound and len(v) > bound:
                raise ValueError(f"{where} is longer than its bound {bound}: {len(v)} characters")
            return v

        return conv_str
    lo, hi = _INT_RANGES[base]

    def conv_int(v: Any) -> int:
        if type(v) is not int:
            if not isinstance(v, (int, np.integer)):
                raise TypeError(f"{where} must be an int ({base}), got {type(v).__name__} {v!r}")
            v = int(v)
        if not lo <= v <= hi:
            raise ValueError(f"{where}={v} is out of range for {base} [{lo}, {hi}]")
        return v

    return conv_int


def _array_converter(
    owner: str,
    field: str,
    elem: tuple,
    length: int | None,
    bound: int | None,
    elem_cls: type | None,
) -> Callable[[Any], list]:
    """Convert any sequence-like value to a list, checking fixed length / bound."""
    where = f"{owner}.{field}"
    kind, spec = elem
    numpy_kinds = None
    dtype = None
    if kind == Nodetype.BASE and spec[0] != "string":
        base = spec[0]
        if base in _FLOATS:
            numpy_kinds, dtype = _NUMPY_KINDS["float"], np.float64
        elif base == "bool":
            numpy_kinds, dtype = _NUMPY_KINDS["bool"], np.bool_
        else:
            numpy_kinds, dtype = _NUMPY_KINDS["int"], np.int64

    def conv(v: Any) -> list:
        if type(v) is list:
            out = v.copy()
        elif isinstance(v, np.ndarray):
            if v.ndim != 1:
                raise ValueError(f"{where} must be 1-D, got an array of shape {v.shape}")
            if numpy_kinds is None or v.dtype.kind not in numpy_kinds:
                raise TypeError(f"{where}: cannot take a numpy array of dtype {v.dtype}")
            out = v.astype(dtype, copy=False).tolist()
        elif isinstance(v, (str, dict)) or not isinstance(v, Iterable):
            raise TypeError(f"{where} must be a sequence, got {type(v).__name__}")
        else:
            out = list(v)
        n = len(out)
        if length is not None and n != length:
            raise ValueError(f"{where} must have exactly {length} elements, got {n}")
        if bound and n > bound:
            raise ValueError(f"{where} has {n} elements, more than its bound {bound}")
        if elem_cls is not None:
            for item in out:
                if type(item) is not elem_cls:
                    raise TypeError(
                        f"{where} elements must be {elem_cls._TYPE_NAME}, got {type(item).__name__}"
                    )
        return out

    return conv


def _message_converter(owner: str, field: str, cls: type) -> Callable[[Any], Any]:
    def conv(v: Any) -> Any:
        if type(v) is not cls:
            raise TypeError(
                f"{owner}.{field} must be a {cls._TYPE_NAME}, got {type(v).__name__}"
            )
        return v

    return conv


# --------------------------------------------------------------------------- class building


@dataclass(frozen=True)
class _Field:
    name: str
    ros_type: str
    annotation: Any
    default: Callable[[], Any]
    convert: Callable[[Any], Any]
    is_byte_array: bool  # fixed uint8/byte array: cyclonedds returns bytes, we store a list


def _ros_type_string(desc: tuple) -> str:
    """The .msg spelling of a field type (``float64[]``, ``std_msgs/Header``, ...)."""
    kind, spec = desc
    if kind == Nodetype.BASE:
        base, bound = spec
        return f"{base}<={bound}" if bound else base
    if kind == Nodetype.NAME:
        return spec.replace("/msg/", "/")
    inner = _ros_type_string(spec[0])
    if kind == Nodetype.ARRAY:
        return f"{inner}[{spec[1]}]"
    return f"{inner}[<={spec[1]}]" if spec[1] else f"{inner}[]"


def _element(desc: tuple) -> tuple[Any, Callable[[], Any], type | None]:
    """IDL annotation, default factory and message class of a non-array field type."""
    kind, spec = desc
    if kind == Nodetype.NAME:
        cls = _class_for(spec)
        return cls, cls, cls
    base, bound = spec
    if base == "string":
        ann = idl.bounded_str[bound] if bound else str
        return ann, str, None
    if base == "wstring":
        raise InterfaceError("wstring fields are not supported by this runtime")
    zero: Any = False if base == "bool" else 0.0 if base in _FLOATS else 0
    return _IDL_PRIMITIVES[base], (lambda: zero), None


def _build_field(owner: str, name: str, desc: tuple, default: Any) -> _Field:
    kind, spec = desc
    ros_type = _ros_type_string(desc)
    if kind in (Nodetype.BASE, Nodetype.NAME):
        ann, factory, cls = _element(desc)
        if cls is not None:
            conv = _message_converter(owner, name, cls)
        else:
            conv = _scalar_converter(owner, name, spec[0], spec[1])
            if default is not None:
                value = conv(default)
                factory = lambda: value  # noqa: E731
        return _Field(name, ros_type, ann, factory, conv, False)
    elem_desc, size = spec
    elem_ann, elem_factory, elem_cls = _element(elem_desc)
    if kind == Nodetype.ARRAY:
        ann = idl.array[elem_ann, size]
        conv = _array_converter(owner, name, elem_desc, size, None, elem_cls)
        if default is not None:
            fixed = conv(default)
            factory = lambda: list(fixed)  # noqa: E731
        else:
            factory = lambda: [elem_factory() for _ in range(size)]  # noqa: E731
        is_bytes = elem_desc[0] == Nodetype.BASE and elem_desc[1][0] in ("uint8", "byte", "char")
        return _Field(name, ros_type, ann, factory, conv, is_bytes)
    ann = idl.sequence[elem_ann, size] if size else idl.sequence[elem_ann]
    conv = _array_converter(owner, name, elem_desc, None, size or None, elem_cls)
    if default is not None:
        initial = conv(default)
        factory = lambda: list(initial)  # noqa: E731
    else:
        factory = list
    return _Field(name, ros_type, ann, factory, conv, False)


class Message:
    """Behaviour shared by all generated message classes (rclpy-like)."""

    __slots__ = ()
    _TYPE_NAME = ""
    _FIELDS: tuple[_Field, ...] = ()
    _CONVERTERS: dict[str, Callable[[Any], Any]] = {}

    def __init__(self, **kwargs: Any) -> None:
        setter = object.__setattr__
        for f in self._FIELDS:
            if f.name in kwargs:
                setter(self, f.name, f.convert(kwargs.pop(f.name)))
            else:
                setter(self, f.name, f.default())
        if kwargs:
            raise TypeError(
                f"{self._TYPE_NAME} has no field(s) {sorted(kwargs)}; "
                f"fields are {[f.name for f in self._FIELDS]}"
            )

    def __setattr__(self, name: str, value: Any) -> None:
        conv = self._CONVERTERS.get(name)
        if conv is None:
            if name == "sample_info":  # cyclonedds' DataReader annotates samples
                return object.__setattr__(self, name, value)
            raise AttributeError(f"{self._TYPE_NAME} has no field '{name}'")
        object.__setattr__(self, name, conv(value))

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(getattr(self, f.name) == getattr(other, f.name) for f in self._FIELDS)

    __hash__ = None  # type: ignore[assignment]  # mutable, like rclpy messages

    def __repr__(self) -> str:
        body = ", ".join(f"{f.name}={getattr(self, f.name)!r}" for f in self._FIELDS)
        return f"{self._TYPE_NAME.replace('/', '.')}({body})"

    def __reduce__(self) -> tuple:
        return (_rebuild, (self._TYPE_NAME, {f.name: getattr(self, f.name) for f in self._FIELDS}))

    @classmethod
    def get_fields_and_field_types(cls) -> dict[str, str]:
        """Field names and their .msg type spelling, in wire order."""
        return {f.name: f.ros_type for f in cls._FIELDS}


def _rebuild(typename: str, fields: dict[str, Any]) -> Message:
    return import_message(typename)(**fields)


def _parse_default_values(text: str) -> dict[str, Any]:
    """Default values written in a .msg (``float64 w 1``); rosbags' parser drops them."""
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


def _fast_factory(cls: type, byte_fields: tuple[str, ...]) -> Callable[..., Any]:
    """Constructor for the deserializer: values are already well typed, skip checks."""
    new = object.__new__
    setter = object.__setattr__

    def make(**values: Any) -> Any:
        obj = new(cls)
        for key, value in values.items():
            setter(obj, key, value)
        for key in byte_fields:
            setter(obj, key, list(values[key]))
        return obj

    return make


def _class_for(name: str) -> type:
    with _lock:
        cls = _classes.get(name)
        if cls is not None:
            return cls
        consts, fields = _fielddefs(name)
        pkg, _, typ = name.split("/")
        if name in _project_defs:
            defaults = _parse_default_values(_project_defs[name].text)
        else:
            defaults = _STANDARD_DEFAULTS.get(name, {})
        built = [_build_field(name, fname, desc, defaults.get(fname)) for fname, desc in fields]
        bases = (IdlStruct, Message)  # XTypes builder requires __base__ is IdlStruct
        namespace = IdlMeta.__prepare__(typ, bases, typename=f"{pkg}::msg::dds_::{typ}_")
        for f in built:
            namespace["__annotations__"][f.name] = f.annotation
        # final + XCDR1 only: what both Jazzy DDS rmws put on the wire.
        namespace["__idl_annotations__"]["extensibility"] = "final"
        namespace["__idl_annotations__"]["xcdrv2"] = False
        namespace["__slots__"] = tuple(f.name for f in built)
        namespace["__module__"] = f"{pkg}.msg"
        namespace["__qualname__"] = typ
        namespace["__doc__"] = f"ROS 2 message {name} (generated by nh_dds_runtime)."
        namespace["_TYPE_NAME"] = name
        namespace["_FIELDS"] = tuple(built)
        namespace["_CONVERTERS"] = {f.name: f.convert for f in built}
        for cname, ctype, cvalue in consts:
            namespace[cname] = float(cvalue) if ctype in _FLOATS else cvalue
        cls = IdlMeta(typ, bases, namespace)
        cls.__idl__.populate()
        fast = _fast_factory(cls, tuple(f.name for f in built if f.is_byte_array))
        for machine in (cls.__idl__.v1_machine, cls.__idl__.v2_machine):
            if hasattr(machine, "type"):  # StructMachine builds samples via machine.type(**kw)
                machine.type = fast
        _classes[name] = cls  # before the codec, which looks the root class up by name
        try:
            _install_codec(cls, name)
        except Exception:
            del _classes[name]
            raise
        return cls


def _install_codec(cls: type, name: str) -> None:
    """Generated XCDR1 encode/decode as serialize/deserialize; cyclonedds' as fallback."""
    encode, decode, _ = build_codec(name, _fielddefs, _class_for)
    machine_serialize = IdlStruct.serialize
    machine_deserialize = IdlStruct.deserialize.__func__

    def serialize(self: Any, buffer: Any = None, endianness: Any = None,
                  use_version_2: bool | None = None) -> bytes:
        """XCDR1 bytes with the 4-byte encapsulation header (00 01 00 00)."""
        if buffer is None and not use_version_2 and endianness in (None, Endianness.Little):
            try:
                return encode(self)
            except (struct.error, TypeError, OverflowError, AttributeError):
                pass  # let cyclonedds name the offending member
        return machine_serialize(self, buffer, endianness, use_version_2)

    def deserialize(klass: type, data: bytes, has_header: bool = True,
                    use_version_2: bool | None = None) -> Any:
        """A message from XCDR1/XCDR2 bytes (little-endian XCDR1 takes the fast path)."""
        if has_header and use_version_2 is None and data[:2] == b"\x00\x01":
            return decode(data)
        if has_header and len(data) < 4:
            raise ValueError(f"{name}: sample of {len(data)} bytes has no encapsulation header")
        return machine_deserialize(klass, data, has_header, use_version_2)

    cls.serialize = serialize
    cls.deserialize = classmethod(deserialize)


def import_message(name: str | type) -> type:
    """The message class for ``pkg/msg/Type`` (generated once, then cached)."""
    if isinstance(name, type) and issubclass(name, Message):
        return name
    return _class_for(normalize_type_name(str(name)))


def type_hash(name: str | type) -> str:
    """REP-2011 type hash ``RIHS01_<hex>`` as Jazzy puts it in endpoint USER_DATA."""
    cls = import_message(name)
    return typestore().hash_rihs01(cls._TYPE_NAME)


def definition_text(name: str | type) -> str:
    """The .msg text of one type: the project's file verbatim, else regenerated from the
    typestore (with the default values rosbags drops restored).

    Recording assembles rosbag2's concatenated schema from these texts
    (nh_bringup.bag.message_definition); the runtime itself needs no schema.
    """
    name = import_message(name)._TYPE_NAME
    if name in _project_defs:
        return _project_defs[name].text
    consts, fields = typestore().fielddefs[name]
    defaults = _STANDARD_DEFAULTS.get(name, {})
    lines = [f"{ctype} {cname}={cvalue}" for cname, ctype, cvalue in consts]
    for fname, desc in fields:
        line = f"{_ros_type_string(desc)} {fname}"
        if fname in defaults:
            line += f" {defaults[fname]}"
        lines.append(line)
    return "\n".join(lines) + "\n"

