"""The compiled decoder (``nh_dds_runtime/_cdr.c``) against the generated Python one.

Both decode every message type here, value by value and type by type (a bool is not
an int, a float32 is the float the generated code gives); both refuse every
truncation; on mutated bytes they agree on what they accept and on what it decodes
to. The rest of the suite (wire equality with rosbags, the codec fuzz) runs through
whichever ``deserialize`` installed, the compiled one where it is built.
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


def _decoders(typename: str) -> tuple[Any, Any]:
    generated = codec.build_codec(typename, fielddefs, _class_for)[1]
    program = codec.decode_program(typename, fielddefs, _class_for)
    assert program is not None, typename
    return generated, partial(codec._cdr.decode, program)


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
def test_both_decoders_give_the_same_message(typename: str, mode: str) -> None:
    generated, compiled = _decoders(typename)
    for seed in range(4) if mode == "random" else range(1):
        msg, _ = build(typename, np.random.default_rng(seed), mode)
        data = msg.serialize()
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
    for program in (("x",), ((99, "a", None, 0),), ((codec._OP_SCALAR, "a", 42, 0),),
                    ((codec._OP_POP, "a", None, 0),), ()):
        with pytest.raises(ValueError, match="program"):
            codec._cdr.decode(program, data)


@needs_cdr
def test_a_type_with_a_field_it_does_not_read_keeps_the_generated_decoder() -> None:
    def defs(name: str) -> tuple:
        if name == "x/msg/W":
            return [], [("a", (codec.Nodetype.BASE, ("float64", 0))),
                        ("w", (codec.Nodetype.BASE, ("wstring", 0)))]
        return fielddefs(name)

    assert codec.decode_program("x/msg/W", defs, lambda _: object) is None
    assert codec.decode_program("nav_msgs/msg/Odometry", fielddefs, _class_for) is not None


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
    """./nh builds it at bootstrap; a machine with cc and Python's headers that has
    no decoder would silently run ~1.14x slower composed."""
    if shutil.which("cc") is None or not Path(sysconfig.get_paths()["include"],
                                               "Python.h").exists():
        pytest.skip("no C compiler or Python headers here")
    assert codec._cdr is not None and codec.COMPILED
