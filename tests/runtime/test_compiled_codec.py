"""The compiled codec (``nh_dds_runtime/_cdr.c``) against the generated Python one.

Both decode every message type here, value by value and type by type (a bool is not
an int, a float32 is the float the generated code gives), and encode it to the same
bytes; both refuse every truncation; on mutated bytes they agree on what they accept
and on what it decodes to; on values a field cannot hold they fail alike (the same
ValueError for a broken length or bound, an error ``serialize`` hands to cyclonedds
otherwise). The rest of the suite (wire equality with rosbags, the codec fuzz) runs
through whichever codec is installed, the compiled one where it is built.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import sysconfig
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from msg_values import EXTRA_TYPES, USED_TYPES, build
from nh_dds_runtime.definitions import fielddefs
from nh_dds_runtime.interfaces import Message, _class_for, import_message

from nh_dds_runtime import codec

needs_cdr = pytest.mark.skipif(codec._cdr is None, reason="the compiled decoder is not built")

REFUSALS = (ValueError, struct.error)  # UnicodeDecodeError is a ValueError


def _codecs(typename: str) -> tuple[Any, Any, Any, Any]:
    """(generated encode, generated decode, compiled encode, compiled decode)"""
    encode, decode, _ = codec.build_codec(typename, fielddefs, _class_for)
    prog = codec.program(typename, fielddefs, _class_for)
    assert prog is not None, typename
    return encode, decode, partial(codec._cdr.encode, prog), partial(codec._cdr.decode, prog)


def _decoders(typename: str) -> tuple[Any, Any]:
    _, generated, _, compiled = _codecs(typename)
    return generated, compiled


def _same(a: Any, b: Any, where: str = "") -> None:
    """Equal values of equal types, all the way down."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} against {type(b).__name__}"
    if isinstance(a, Message):
        for f in a._FIELDS:
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and a != a:
        assert b != b, where  # NaN is NaN
    else:
        assert a == b, f"{where}: {a!r} against {b!r}"


@needs_cdr
@pytest.mark.parametrize("typename", USED_TYPES + EXTRA_TYPES)
@pytest.mark.parametrize("mode", ["random", "empty", "long"])
def test_both_codecs_give_the_same_message_and_bytes(typename: str, mode: str) -> None:
    encode, generated, compiled_encode, compiled = _codecs(typename)
    for seed in range(4) if mode == "random" else range(1):
        msg, _ = build(typename, np.random.default_rng(seed), mode)
        data = encode(msg)
        assert compiled_encode(msg) == data, typename
        _same(generated(data), compiled(data), typename)
        _same(compiled(data), msg, typename)
        _same(compiled(bytearray(data)), msg, typename)  # any buffer, as DDS hands over


@needs_cdr
@pytest.mark.parametrize("typename", USED_TYPES)
def test_both_decoders_refuse_every_truncation(typename: str) -> None:
    generated, compiled = _decoders(typename)
    data = build(typename, np.random.default_rng(1))[0].serialize()
    for cut in range(4, len(data)):
        with pytest.raises(REFUSALS):
            generated(data[:cut])
        with pytest.raises(ValueError):
            compiled(data[:cut])


NODE_TYPES = ["sensor_msgs/msg/JointState", "nav_msgs/msg/Odometry",
              "std_msgs/msg/Float64MultiArray", "nh_msgs/msg/ReducedVelocityStamped",
              "nh_msgs/msg/TrackerDiagnostics", "rosgraph_msgs/msg/Clock"]


@needs_cdr
@pytest.mark.parametrize("typename", NODE_TYPES)
@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_on_mutated_bytes_the_decoders_agree(typename: str, data: st.DataObject) -> None:
    generated, compiled = _decoders(typename)
    seed = data.draw(st.integers(0, 50))
    raw = bytearray(build(typename, np.random.default_rng(seed))[0].serialize())
    for _ in range(data.draw(st.integers(1, 4))):
        at = data.draw(st.integers(4, len(raw) - 1))
        raw[at] = data.draw(st.integers(0, 255))
    raw = bytes(raw[:data.draw(st.integers(4, len(raw)))])
    try:
        expected = generated(raw)
    except REFUSALS:
        with pytest.raises(ValueError):
            compiled(raw)
        return
    _same(compiled(raw), expected, typename)


@needs_cdr
def test_foreign_headers_and_bad_programs_are_refused_not_crashed() -> None:
    _, compiled = _decoders("sensor_msgs/msg/JointState")
    data = import_message("sensor_msgs/msg/JointState")().serialize()
    for header in (b"\x00\x00", b"\x00\x07", b"\x01\x01"):
        with pytest.raises(ValueError, match="XCDR1"):
            compiled(header + data[2:])
    with pytest.raises(ValueError, match="XCDR1"):
        compiled(b"\x00")
    # a count of nested messages beyond the bytes left is refused before allocating
    _, compiled = _decoders("std_msgs/msg/Float64MultiArray")
    data = import_message("std_msgs/msg/Float64MultiArray")().serialize()
    with pytest.raises(ValueError, match="sequence length"):
        compiled(data[:4] + (2**31).to_bytes(4, "little") + data[8:])  # layout.dim
    cls = import_message("std_msgs/msg/Header")
    for prog in (("x",), (cls, ((99, "frame_id", None, 0),)),
                 (cls, ((codec._OP_SCALAR, "frame_id", 42, 0),)),
                 (cls, (("a",),)), (), (cls, ((codec._OP_STRUCT, "stamp", ("y",), 0),))):
        with pytest.raises(ValueError, match="program"):
            codec._cdr.decode(prog, data)
        with pytest.raises(ValueError, match="program"):
            codec._cdr.encode(prog, cls())


def _failure(call: Any) -> tuple[type, str] | None:
    try:
        call()
    except Exception as exc:  # noqa: BLE001 - the kind of failure is what is compared
        return type(exc), str(exc)
    return None


CAUGHT_BY_SERIALIZE = (struct.error, TypeError, OverflowError, AttributeError)


@needs_cdr
@pytest.mark.parametrize(("typename", "field", "value"), [
    ("geometry_msgs/msg/PoseWithCovariance", "covariance", [1.0] * 37),  # fixed length
    ("sensor_msgs/msg/CameraInfo", "d", [1e300, float("inf"), -0.0]),  # float64 seq
    ("sensor_msgs/msg/JointState", "position", ["x"]),  # not a number
    ("sensor_msgs/msg/JointState", "name", ["a", 1]),  # not a str
    ("sensor_msgs/msg/JointState", "name", ["\ud800"]),  # unencodable str
    ("geometry_msgs/msg/PolygonStamped", "polygon.points", ["not a point"]),
    ("std_msgs/msg/UInt8MultiArray", "data", [1, 300]),  # bytes range: a ValueError
    ("std_msgs/msg/UInt8MultiArray", "data", [True, 7]),
    ("std_msgs/msg/Int64MultiArray", "data", [2**63]),  # out of range
    ("std_msgs/msg/Int64MultiArray", "data", [1.5]),
    ("std_msgs/msg/MultiArrayDimension", "size", -1),  # uint32 scalar out of range
    ("std_msgs/msg/MultiArrayDimension", "size", 2**32),
    ("std_msgs/msg/MultiArrayDimension", "label", 7),
    ("sensor_msgs/msg/ChannelFloat32", "values", [1e300, -1e300]),  # array('f'): inf
    ("geometry_msgs/msg/Point32", "x", 1e300),  # float32 scalar: struct refuses
    ("geometry_msgs/msg/Point32", "x", float("nan")),
    ("sensor_msgs/msg/NavSatFix", "status.status", 200),  # int8 out of range
    ("rmw_dds_common/msg/ParticipantEntitiesInfo", "gid.data", [1] * 17),  # char[16]
    ("rmw_dds_common/msg/ParticipantEntitiesInfo", "node_entities_info_seq",
     [None]),
    ("diagnostic_msgs/msg/DiagnosticArray", "status", [object()]),
])
def test_values_a_field_cannot_hold_fail_alike(typename: str, field: str, value: Any) -> None:
    encode, _, compiled_encode, _ = _codecs(typename)
    msg = build(typename, np.random.default_rng(3))[0]
    *path, last = field.split(".")
    target = msg
    for part in path:
        target = getattr(target, part)
    codec.store_field(target, last, value)  # past the checks, as an in-place edit is
    expected, got = _failure(lambda: encode(msg)), _failure(lambda: compiled_encode(msg))
    if expected is None:
        assert got is None and compiled_encode(msg) == encode(msg)
    elif issubclass(expected[0], CAUGHT_BY_SERIALIZE):
        assert got is not None and issubclass(got[0], CAUGHT_BY_SERIALIZE), (expected, got)
    else:  # a ValueError the caller sees: the same one
        assert got == expected


@needs_cdr
@pytest.mark.parametrize("elem", [(codec.Nodetype.BASE, ("float64", 0)),
                                  (codec.Nodetype.BASE, ("string", 3))])
def test_a_bounded_sequence_too_long_fails_alike(elem: tuple) -> None:
    class Bounded:  # no such interface ships: a type of its own, as codec.program takes
        __slots__ = ("v",)
        _TYPE_NAME = "x/msg/Bounded"

    def defs(name: str) -> tuple:
        return [], [("v", (codec.Nodetype.SEQUENCE, (elem, 2)))]

    encode = codec.build_codec("x/msg/Bounded", defs, lambda _: Bounded)[0]
    compiled_encode = partial(codec._cdr.encode, codec.program("x/msg/Bounded", defs,
                                                               lambda _: Bounded))
    msg = Bounded()
    fits = [1.0, 2.0] if elem[1][0] == "float64" else ["abc", ""]
    for value in (fits, fits + fits[:1], ["abcd"] if elem[1][0] == "string" else fits):
        msg.v = value
        assert _failure(lambda: compiled_encode(msg)) == _failure(lambda: encode(msg))
    msg.v = fits + fits[:1]
    assert _failure(lambda: encode(msg)) == (ValueError, "x/msg/Bounded.v exceeds its bound")
    msg.v = fits
    assert compiled_encode(msg) == encode(msg)


@needs_cdr
def test_bounds_and_bool_sequences_encode_as_the_generated_code_does() -> None:
    encode, _, compiled_encode, _ = _codecs("rmw_dds_common/msg/ParticipantEntitiesInfo")
    msg = build("rmw_dds_common/msg/ParticipantEntitiesInfo", np.random.default_rng(0))[0]
    node = import_message("rmw_dds_common/msg/NodeEntitiesInfo")()
    codec.store_field(node, "node_name", "n" * 257)  # string<=256
    codec.store_field(msg, "node_entities_info_seq", [node])
    expected = _failure(lambda: encode(msg))
    assert expected is not None and expected[0] is ValueError
    assert _failure(lambda: compiled_encode(msg)) == expected
    encode, _, compiled_encode, _ = _codecs("nh_msgs/msg/TrackerDiagnostics")
    msg = build("nh_msgs/msg/TrackerDiagnostics", np.random.default_rng(0))[0]
    for field, desc in fielddefs("nh_msgs/msg/TrackerDiagnostics")[1]:
        if desc[0] == codec.Nodetype.BASE and desc[1][0] == "bool":
            codec.store_field(msg, field, 2)  # struct "?": by truth, one byte 01
    assert compiled_encode(msg) == encode(msg)


@needs_cdr
def test_a_type_with_a_field_it_does_not_handle_keeps_the_generated_codec() -> None:
    def defs(name: str) -> tuple:
        if name == "x/msg/W":
            return [], [("a", (codec.Nodetype.BASE, ("float64", 0))),
                        ("w", (codec.Nodetype.BASE, ("wstring", 0)))]
        return fielddefs(name)

    assert codec.program("x/msg/W", defs, lambda _: object) is None
    assert codec.program("nav_msgs/msg/Odometry", fielddefs, _class_for) is not None


@needs_cdr
def test_the_installed_deserialize_is_the_compiled_one_unless_nh_cdr_says_python() -> None:
    probe = ("from nh_dds_runtime import codec; from nh_dds_runtime.interfaces import "
             "import_message as m; J = m('sensor_msgs/msg/JointState'); j = J(); "
             "j.name = ['a']; j.position = [1.5]; "
             "print(codec.COMPILED, J.deserialize(j.serialize()) == j)")
    for setting, expected in (("", "True True"), ("python", "False True")):
        env = dict(os.environ, NH_CDR=setting)
        out = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True,
                             text=True, timeout=120)
        assert out.stdout.split() == expected.split(), (setting, out.stdout, out.stderr[-400:])


def test_it_is_built_where_a_compiler_is() -> None:
    """./nh builds it at bootstrap; a machine with cc and Python's headers without it
    would silently run the composed graph ~1.15x slower."""
    if shutil.which("cc") is None or not Path(sysconfig.get_paths()["include"],
                                               "Python.h").exists():
        pytest.skip("no C compiler or Python headers here")
    assert codec._cdr is not None
    if os.environ.get("NH_CDR") != "python":  # the suite run on the fallback on purpose
        assert codec.COMPILED


@needs_cdr
def test_a_value_whose_conversion_mutates_the_message_does_not_crash_it() -> None:
    """__float__ / __getattr__ run Python code in the middle of an encode: one that
    empties the very list being encoded must not leave the encoder reading freed items."""
    _, _, compiled_encode, _ = _codecs("geometry_msgs/msg/PolygonStamped")
    msg = import_message("geometry_msgs/msg/PolygonStamped")()
    points: list[Any] = []

    class Evil:
        def __getattr__(self, name: str) -> float:
            points.clear()  # drops every other item's last reference
            return 1.0

    Point32 = import_message("geometry_msgs/msg/Point32")
    points.extend([Point32(), Evil(), Point32(x=2.0)])
    codec.store_field(msg.polygon, "points", points)
    data = compiled_encode(msg)  # the items as they were when the encode began
    back = type(msg).deserialize(data)
    assert [p.x for p in back.polygon.points] == [0.0, 1.0, 2.0]

    class EvilFloat:
        def __float__(self) -> float:
            values.clear()
            return 3.0

    _, _, compiled_encode, _ = _codecs("sensor_msgs/msg/JointState")
    js = import_message("sensor_msgs/msg/JointState")()
    values: list[Any] = [1.0, EvilFloat(), 2.5]
    codec.store_field(js, "position", values)
    assert type(js).deserialize(compiled_encode(js)).position == [1.0, 3.0, 2.5]
