"""ROS 2 message classes generated at runtime from interface definitions.

No interface is written twice: the definitions come from ``definitions`` (rosbags'
Jazzy typestore for standard packages, definition files for the rest). Each message,
and each half of a service, becomes a final, keyless cyclonedds ``IdlStruct`` whose DDS
type name is the one a Jazzy rmw uses (``pkg::msg::dds_::Type_``,
``pkg::srv::dds_::Type_Request_``), so the XCDR1 bytes it produces are the ROS 2 wire
format. ``import_service('pkg/srv/Type')`` gives a class with ``Request``,
``Response`` and ``Event``, like rclpy's generated service classes.

The classes behave like rclpy's generated messages: keyword construction with
defaults, typed attribute assignment (typos raise), constants as class attributes.
Array fields are stored as Python lists; lists, tuples, numpy arrays, ``array.array``
and ``bytes`` are accepted on assignment.

Private cyclonedds API: ``cyclonedds.idl._main.IdlMeta`` (building an ``IdlStruct``
class from a computed namespace) and ``cyclonedds.idl._support.Endianness``.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import types as idl
from cyclonedds.idl._main import IdlMeta
from cyclonedds.idl._support import Endianness
from rosbags.interfaces import Nodetype

from .codec import MESSAGE_BASE, build_codec, compiled_codec, store_field
from .definitions import (
    InterfaceError,
    defaults,
    definition_text,
    fielddefs,
    interface_dirs,
    normalize_type_name,
    ros_type_string,
    service_parts,
    typestore,
)
from .type_description import type_hash as rihs01

__all__ = [
    "InterfaceError",
    "Message",
    "import_message",
    "import_service",
    "interface_dirs",
    "service_wire_type",
    "definition_text",
    "normalize_type_name",
    "type_hash",
    "typestore",
]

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
_classes: dict[str, type] = {}
_services: dict[str, type] = {}
_wire_types: dict[str, type] = {}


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
    fast: Any = None  # the values ``convert`` keeps or just copies (see Message._FAST)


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
    ros_type = ros_type_string(desc)
    if kind in (Nodetype.BASE, Nodetype.NAME):
        ann, factory, cls = _element(desc)
        if cls is not None:
            conv = _message_converter(owner, name, cls)
            fast: Any = cls
        else:
            base, bound = spec
            conv = _scalar_converter(owner, name, base, bound)
            if default is not None:
                value = conv(default)
                factory = lambda: value  # noqa: E731
            fast = (float if base in _FLOATS else bool if base == "bool"
                    else str if base == "string" and not bound else None)
            if base in _INT_RANGES:
                lo, hi = _INT_RANGES[base]
                fast = (_FAST_INT, max(lo, -(2**63)), min(hi, 2**63 - 1))
        return _Field(name, ros_type, ann, factory, conv, False, fast)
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
        return _Field(name, ros_type, ann, factory, conv, is_bytes,
                      None if elem_cls else (_FAST_LIST, size, 0))
    ann = idl.sequence[elem_ann, size] if size else idl.sequence[elem_ann]
    conv = _array_converter(owner, name, elem_desc, None, size or None, elem_cls)
    if default is not None:
        initial = conv(default)
        factory = lambda: list(initial)  # noqa: E731
    else:
        factory = list
    return _Field(name, ros_type, ann, factory, conv, False,
                  None if elem_cls else (_FAST_LIST, -1, size or 0))


#: Message._FAST codes (read by _cdr.c's MessageBase): an exact int in [lo, hi]; a list
#: of primitives (length -1: any, bound 0: none), stored as a copy
_FAST_INT, _FAST_LIST = 0, 1


class Message(MESSAGE_BASE):
    """Behaviour shared by all generated message classes (rclpy-like).

    Assigning a field converts the value (rclpy-like typed fields; a typo raises,
    :meth:`_store_checked`). Where ``_cdr`` is built, its ``MessageBase`` (why:
    ``_cdr.c``) stores at once what the converter would keep or just copy (``_FAST``);
    without it the Python ``__setattr__`` below does so for the plain types.
    """

    __slots__ = ()
    _TYPE_NAME = ""
    _FIELDS: tuple[_Field, ...] = ()
    _CONVERTERS: dict[str, Callable[[Any], Any]] = {}
    #: field -> what its converter keeps unchanged or only copies: a type (float, bool,
    #: str without a bound, the field's message class), (_FAST_INT, lo, hi) or
    #: (_FAST_LIST, length, bound); such a value is stored without calling the converter
    _FAST: dict[str, Any] = {}

    def __init__(self, **kwargs: Any) -> None:
        for f in self._FIELDS:
            if f.name in kwargs:
                store_field(self, f.name, f.convert(kwargs.pop(f.name)))
            else:
                store_field(self, f.name, f.default())
        if kwargs:
            raise TypeError(
                f"{self._TYPE_NAME} has no field(s) {sorted(kwargs)}; "
                f"fields are {[f.name for f in self._FIELDS]}"
            )

    def _store_checked(self, name: str, value: Any) -> None:
        conv = self._CONVERTERS.get(name)
        if conv is None:
            if name == "sample_info":  # cyclonedds' DataReader annotates samples
                return store_field(self, name, value)
            raise AttributeError(f"{self._TYPE_NAME} has no field '{name}'")
        store_field(self, name, conv(value))

    if MESSAGE_BASE is object:  # no compiled stores: the same rules in Python
        def __setattr__(self, name: str, value: Any) -> None:
            if type(value) is self._FAST.get(name):  # plain types: no converter call
                return object.__setattr__(self, name, value)
            self._store_checked(name, value)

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


def _fast_factory(cls: type, byte_fields: tuple[str, ...]) -> Callable[..., Any]:
    """Constructor for the deserializer: values are already well typed, skip checks."""
    new = object.__new__
    setter = store_field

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
        consts, fields = fielddefs(name)
        pkg, kind, typ = name.split("/")
        given = defaults(name)
        built = [_build_field(name, fname, desc, given.get(fname)) for fname, desc in fields]
        bases = (IdlStruct, Message)  # XTypes builder requires __base__ is IdlStruct
        namespace = IdlMeta.__prepare__(typ, bases, typename=f"{pkg}::{kind}::dds_::{typ}_")
        for f in built:
            namespace["__annotations__"][f.name] = f.annotation
        # final + XCDR1 only: what both Jazzy DDS rmws put on the wire.
        namespace["__idl_annotations__"]["extensibility"] = "final"
        namespace["__idl_annotations__"]["xcdrv2"] = False
        namespace["__slots__"] = tuple(f.name for f in built)
        namespace["__module__"] = f"{pkg}.{kind}"
        namespace["__qualname__"] = typ
        namespace["__doc__"] = f"ROS 2 message {name} (generated by nh_dds_runtime)."
        namespace["_TYPE_NAME"] = name
        namespace["_FIELDS"] = tuple(built)
        namespace["_CONVERTERS"] = {f.name: f.convert for f in built}
        namespace["_FAST"] = {f.name: f.fast for f in built if f.fast is not None}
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
    """XCDR1 encode/decode as serialize/deserialize: compiled where ``_cdr`` is built,
    else generated (only then: generating costs ~1.7 ms a type at start-up);
    cyclonedds' as fallback."""
    encode, decode = (compiled_codec(name, fielddefs, _class_for)
                      or build_codec(name, fielddefs, _class_for)[:2])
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
    """The message class for ``pkg/msg/Type`` (or a service half such as
    ``pkg/srv/Type_Request``), generated once, then cached."""
    if isinstance(name, type) and issubclass(name, Message):
        return name
    return _class_for(normalize_type_name(str(name)))


def import_service(name: str | type) -> type:
    """The service class for ``pkg/srv/Type``: ``.Request``, ``.Response``, ``.Event``
    message classes, as rclpy's generated ``pkg.srv.Type``."""
    if isinstance(name, type) and hasattr(name, "Request") and hasattr(name, "Response"):
        return name
    request, response, event = service_parts(str(name))
    base = request[: -len("_Request")]
    with _lock:
        cls = _services.get(base)
        if cls is None:
            pkg, _, typ = base.split("/")
            cls = _services[base] = type(typ, (), {
                "__module__": f"{pkg}.srv", "__qualname__": typ,
                "__doc__": f"ROS 2 service {base} (generated by nh_dds_runtime).",
                "_TYPE_NAME": base, "Request": _class_for(request),
                "Response": _class_for(response), "Event": _class_for(event)})
        return cls


def service_wire_type(msg_type: type) -> type:
    """The DDS topic type of a service request or response: rmw_cyclonedds' request
    header (``uint64`` client id, ``int64`` sequence number) followed by the message's
    fields, under the message's DDS type name. Cyclone validates every written and
    received sample against its topic type, so the type must describe the header too;
    samples are written and taken as bytes, never built from this class."""
    with _lock:
        wire = _wire_types.get(msg_type._TYPE_NAME)
        if wire is None:
            typename = msg_type.__idl_typename__
            namespace = IdlMeta.__prepare__(msg_type.__name__, (IdlStruct,), typename=typename)
            namespace["__annotations__"].update(client_id=idl.uint64, sequence_number=idl.int64)
            for f in msg_type._FIELDS:
                namespace["__annotations__"][f.name] = f.annotation
            namespace["__idl_annotations__"]["extensibility"] = "final"
            namespace["__idl_annotations__"]["xcdrv2"] = False
            wire = IdlMeta(msg_type.__name__, (IdlStruct,), namespace)
            wire.__idl__.populate()
            _wire_types[msg_type._TYPE_NAME] = wire
        return wire


def type_hash(name: str | type) -> str:
    """REP-2011 type hash ``RIHS01_<hex>`` of a message or service, as rosidl computes it
    (Jazzy puts it in endpoint USER_DATA)."""
    if isinstance(name, type):
        name = name._TYPE_NAME
    return rihs01(str(name))
