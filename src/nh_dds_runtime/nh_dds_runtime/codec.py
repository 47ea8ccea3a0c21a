"""Generated XCDR1 (little-endian, final) encoders/decoders per message class.

cyclonedds' Python serializer interprets a tree of "machines" field by field (about
25 us for a JointState). Here each class gets straight-line Python code instead:
alignment is tracked while generating, so runs of fixed-size fields (a Header stamp,
a 36-double covariance) become one precompiled ``struct`` call, and primitive
sequences go through ``array``. The wire format is the one cyclonedds and rosbags
produce (the tests compare all three); anything unusual -- big-endian input, XCDR2,
an explicit buffer -- falls back to cyclonedds' own machinery.

Both directions have a compiled fast path, ``_cdr.c`` (why: its header), which runs a
program built here (:func:`program`) from the same field definitions; the generated
code is the fallback where it is not built or ``NH_CDR=python``. ``_cdr.c`` also gives
the message classes their base (:data:`MESSAGE_BASE`: field stores in C).
"""

from __future__ import annotations

import os
import struct
import sys
from array import array
from collections.abc import Callable
from functools import partial
from typing import Any

from rosbags.interfaces import Nodetype

try:  # the compiled codec (_cdr.c), built by ./nh's bootstrap where a C compiler is
    from . import _cdr
except ImportError:
    _cdr = None
if getattr(_cdr, "PROGRAM_VERSION", None) != 3:  # a build of another layout: not used
    _cdr = None

__all__ = ["build_codec", "compiled_codec", "program"]

#: encode and decode with _cdr.c where it is built, unless NH_CDR=python (the A/B)
COMPILED = _cdr is not None and os.environ.get("NH_CDR", "") != "python"
#: the base of the generated message classes: _cdr.c's typed attribute stores where
#: compiled (why: its header), else object (Message's Python __setattr__ does the same)
MESSAGE_BASE: type = _cdr.MessageBase if COMPILED else object
#: a store past the message classes' conversions, for values already converted
#: (object.__setattr__ refuses to skip a C-level __setattr__)
store_field: Callable[[Any, str, Any], None] = _cdr.store if COMPILED else object.__setattr__

_CODE = {
    "bool": "?", "byte": "B", "char": "B", "uint8": "B", "int8": "b", "int16": "h",
    "uint16": "H", "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q",
    "float32": "f", "float64": "d",
}
_ARRAY_CODE = {"b": "b", "B": "B", "h": "h", "H": "H", "i": "i", "I": "I", "q": "q",
               "Q": "Q", "f": "f", "d": "d"}
_TRUNC = "sequence length beyond the end of the sample"
_LITTLE = sys.byteorder == "little"
_ZEROS = tuple(b"\0" * n for n in range(8))
for _code, _size in (("i", 4), ("I", 4), ("q", 8), ("Q", 8), ("h", 2), ("H", 2)):
    if array(_code).itemsize != _size:  # exotic platform: use struct everywhere
        _LITTLE = False


class _Gen:
    """Emits Python source while tracking what is known about the stream offset.

    ``mod``/``rem``: the payload offset (after the 4-byte header) is ``rem`` modulo
    ``mod``; ``mod == 1`` means unknown. Fixed-size fields accumulate in a pending
    ``struct`` format until something variable-sized forces a flush.
    """

    def __init__(self, consts: dict[str, Any]) -> None:
        self.lines: list[str] = []
        self.depth = 1
        self.mod, self.rem = 8, 0
        self.fmt = ""
        self.items: list[str] = []
        self.consts = consts
        self.n = 0

    def tmp(self, prefix: str) -> str:
        self.n += 1
        return f"{prefix}{self.n}"

    def const(self, value: Any, prefix: str = "_c") -> str:
        for key, existing in self.consts.items():
            if existing is value:
                return key
        name = self.tmp(prefix)
        self.consts[name] = value
        return name

    def line(self, text: str) -> None:
        self.lines.append("    " * self.depth + text)

    def unknown(self) -> None:
        self.mod, self.rem = 1, 0

    def static_pad(self, a: int) -> int | None:
        """Padding to reach alignment ``a`` if it is known now, else None."""
        a = min(a, 8)
        if a == 1:
            return 0
        if self.mod >= a:
            return (-self.rem) % a
        return None

    def advance(self, nbytes: int) -> None:
        if self.mod > 1:
            self.rem = (self.rem + nbytes) % self.mod

    def align(self, a: int) -> None:
        """Align to ``a``: as padding in the pending format when the offset is known,
        else by code that computes it at run time (after flushing)."""
        pad = self.static_pad(a)
        if pad is None:
            self.flush()
            self.line(self.runtime_align(min(a, 8) - 1))
            self.mod, self.rem = min(a, 8), 0
        elif pad:
            self.fmt += f"{pad}x"
            self.advance(pad)

    def pend(self, code: str, count: int | None = None) -> None:
        """Add one ``code`` value (or an array of ``count``) to the pending format,
        aligned to its item size."""
        size = struct.calcsize(code)
        self.align(size)
        self.fmt += code if count is None else f"{count}{code}"
        self.advance(size if count is None else size * count)

    def after_sequence(self, size: int) -> None:
        """What is known of the offset after a sequence of ``size``-byte items: a
        multiple of 4 (count) plus whole items."""
        if size >= 4:
            self.mod, self.rem = 4, 0
        elif size == 2:
            self.mod, self.rem = 2, 0
        else:
            self.unknown()

    def flush(self) -> None:
        raise NotImplementedError

    def runtime_align(self, mask: int) -> str:
        """Source line aligning the stream offset to ``mask + 1`` at run time."""
        raise NotImplementedError


class _Encoder(_Gen):
    def flush(self) -> None:
        if self.fmt:
            packer = self.const(struct.Struct("<" + self.fmt).pack, "_p")
            self.line(f"out += {packer}({', '.join(self.items)})")
            self.fmt, self.items = "", []

    def runtime_align(self, mask: int) -> str:
        # the offset counts from the 4-byte encapsulation header
        return f"out += _Z[(4 - len(out)) & {mask}]"

    def scalar(self, code: str, expr: str) -> None:
        self.pend(code)
        self.items.append(expr)

    def string(self, expr: str, bound: int, where: str) -> None:
        t = self.tmp("_s")
        if bound:
            msg = repr(f"{where} exceeds its bound {bound}")
            self.line(f"if len({expr}) > {bound}: raise ValueError({msg})")
        self.line(f"{t} = {expr}.encode()")
        self.scalar("I", f"len({t}) + 1")
        self.flush()
        self.line(f"out += {t}")
        self.line("out += b'\\0'")
        self.unknown()

    def count(self, t: str) -> None:
        self.scalar("I", f"len({t})")

    def primitive_seq(self, code: str, t: str) -> None:
        size = struct.calcsize(code)
        self.count(t)
        self.flush()
        pad = self.static_pad(size)
        self.line(f"if {t}:")
        self.depth += 1
        if pad is None:
            self.line(self.runtime_align(min(size, 8) - 1))
        elif pad:
            self.line(f"out += _Z[{pad}]")
        if code in ("?", "B"):
            self.line(f"out += bytes({t})")
        elif _LITTLE:
            self.line(f"out += _array({code!r}, {t}).tobytes()")
        else:
            self.line(f"out += _struct.pack('<%d{code}' % len({t}), *{t})")
        self.depth -= 1
        self.after_sequence(size)


class _Decoder(_Gen):
    def __init__(self, consts: dict[str, Any]) -> None:
        super().__init__(consts)
        self.targets: list[tuple[str, int, int]] = []  # (variable, first index, count)
        self.nvals = 0
        self.builds: list[str] = []  # object constructions waiting for the pending unpack

    def flush(self) -> None:
        if self.fmt:
            st = struct.Struct("<" + self.fmt)
            unpacker = self.const(st.unpack_from, "_u")
            g = self.tmp("_g")
            self.line(f"{g} = {unpacker}(data, pos)")
            self.line(f"pos += {st.size}")
            for var, first, count in self.targets:
                if count < 0:
                    self.line(f"{var} = {g}[{first}]")
                else:
                    self.line(f"{var} = list({g}[{first}:{first + count}])")
            self.fmt, self.targets, self.nvals = "", [], 0
        for build in self.builds:
            self.line(build)
        self.builds = []

    def runtime_align(self, mask: int) -> str:
        return f"pos += (4 - pos) & {mask}"

    def scalar(self, code: str, var: str) -> None:
        self.pend(code)
        self.targets.append((var, self.nvals, -1))
        self.nvals += 1

    def fixed(self, code: str, count: int, var: str) -> None:
        self.pend(code, count)
        self.targets.append((var, self.nvals, count))
        self.nvals += count

    def string(self, var: str) -> None:
        n = self.tmp("_n")
        self.scalar("I", n)
        self.flush()
        self.line(f"{var} = data[pos:pos + {n} - 1].decode() if {n} else ''")
        self.line(f"pos += {n}")
        self.unknown()

    def primitive_seq(self, code: str, var: str) -> None:
        size = struct.calcsize(code)
        n = self.tmp("_n")
        self.scalar("I", n)
        self.flush()
        pad = self.static_pad(size)
        # A count larger than the bytes left is refused before anything is allocated.
        self.line(f"if {size} * {n} > len(data) - pos: raise ValueError({_TRUNC!r})")
        self.line(f"if {n}:")
        self.depth += 1
        if pad is None:
            self.line(self.runtime_align(min(size, 8) - 1))
        elif pad:
            self.line(f"pos += {pad}")
        end = f"pos + {n}" if size == 1 else f"pos + {size} * {n}"
        if code == "?":
            self.line(f"{var} = [b != 0 for b in data[pos:{end}]]")
        elif code == "B":
            self.line(f"{var} = list(data[pos:{end}])")
        elif _LITTLE:
            self.line(f"{var} = _array({code!r}, data[pos:{end}]).tolist()")
        else:
            self.line(f"{var} = list(_struct.unpack_from('<%d{code}' % {n}, data, pos))")
        self.line(f"pos = {end}")
        self.depth -= 1
        self.line("else:")
        self.line(f"    {var} = []")
        self.after_sequence(size)


def _fields(typename: str, fielddefs: Callable[[str], tuple]) -> list[tuple[str, tuple]]:
    return list(fielddefs(typename)[1])


def _encode_struct(gen: _Encoder, typename: str, expr: str, fielddefs: Callable,
                   classes: Callable[[str], type]) -> None:
    for name, desc in _fields(typename, fielddefs):
        _encode_value(gen, desc, f"{expr}.{name}", f"{typename}.{name}", fielddefs, classes)


def _encode_value(gen: _Encoder, desc: tuple, expr: str, where: str, fielddefs: Callable,
                  classes: Callable) -> None:
    kind, spec = desc
    if kind == Nodetype.BASE:
        if spec[0] == "string":
            gen.string(expr, spec[1], where)
        else:
            gen.scalar(_CODE[spec[0]], expr)
        return
    if kind == Nodetype.NAME:
        _encode_struct(gen, spec, expr, fielddefs, classes)
        return
    elem, size = spec
    t = gen.tmp("_t")
    gen.line(f"{t} = {expr}")
    if kind == Nodetype.ARRAY:
        gen.line(f"if len({t}) != {size}: raise ValueError({where!r} + ' must have {size} "
                 "elements')")
    elif size:
        gen.line(f"if len({t}) > {size}: raise ValueError({where!r} + ' exceeds its bound')")
    if elem[0] == Nodetype.BASE and elem[1][0] != "string":
        code = _CODE[elem[1][0]]
        if kind == Nodetype.ARRAY:
            if code == "B":
                gen.pend("s", size)  # one bytes item, same layout as size x "B"
                gen.items.append(f"bytes({t})")
            else:
                gen.pend(code, size)
                gen.items.append(f"*{t}")
        else:
            gen.primitive_seq(code, t)
        return
    if kind == Nodetype.SEQUENCE:
        gen.count(t)
    gen.flush()
    item = gen.tmp("_i")
    gen.line(f"for {item} in {t}:")
    gen.depth += 1
    gen.unknown()
    _encode_value(gen, elem, item, where + "[]", fielddefs, classes)
    gen.flush()
    gen.line("pass")
    gen.depth -= 1
    gen.unknown()


def _decode_struct(gen: _Decoder, typename: str, var: str, fielddefs: Callable,
                   classes: Callable[[str], type]) -> None:
    klass = classes(typename)
    cls = gen.const(klass, "_C")
    names = []
    for name, desc in _fields(typename, fielddefs):
        v = gen.tmp("_v")
        _decode_value(gen, desc, v, fielddefs, classes)
        names.append((name, v))
    # Built after the pending unpack, so a run of fixed fields spanning nested
    # messages (Header.stamp, a Pose) stays one struct call.
    gen.builds.append(f"{var} = _new({cls})")
    # Each field through its slot's own setter: the message classes' __setattr__
    # converts and checks (user code), decoded values are already well typed.
    gen.builds.extend(f"{gen.const(klass.__dict__[name].__set__, '_s')}({var}, {v})"
                      for name, v in names)


def _decode_value(gen: _Decoder, desc: tuple, var: str, fielddefs: Callable,
                  classes: Callable) -> None:
    kind, spec = desc
    if kind == Nodetype.BASE:
        if spec[0] == "string":
            gen.string(var)
        else:
            gen.scalar(_CODE[spec[0]], var)
        return
    if kind == Nodetype.NAME:
        _decode_struct(gen, spec, var, fielddefs, classes)
        return
    elem, size = spec
    if elem[0] == Nodetype.BASE and elem[1][0] != "string":
        code = _CODE[elem[1][0]]
        if kind == Nodetype.ARRAY:
            gen.fixed(code, size, var)
        else:
            gen.primitive_seq(code, var)
        return
    n = gen.tmp("_n")
    if kind == Nodetype.SEQUENCE:
        gen.scalar("I", n)
        count = n
    else:
        count = str(size)
    gen.flush()
    if kind == Nodetype.SEQUENCE:
        # every element takes at least one byte (a string four): a count beyond the
        # bytes left is refused before the loop allocates anything
        gen.line(f"if {n} > len(data) - pos: raise ValueError({_TRUNC!r})")
    gen.line(f"{var} = []")
    gen.line(f"for _ in range({count}):")
    gen.depth += 1
    gen.unknown()
    item = gen.tmp("_e")
    _decode_value(gen, elem, item, fielddefs, classes)
    gen.flush()
    gen.line(f"{var}.append({item})")
    gen.depth -= 1
    gen.unknown()


def build_codec(
    typename: str, fielddefs: Callable[[str], tuple], classes: Callable[[str], type]
) -> tuple[Callable[[Any], bytes], Callable[[Any], Any], str]:
    """(encode(msg) -> bytes with header, decode(data) -> msg, generated source)."""
    consts: dict[str, Any] = {
        "_Z": _ZEROS, "_array": array, "_struct": struct,
        "_new": object.__new__,
    }
    enc = _Encoder(consts)
    enc.line("out = bytearray(b'\\x00\\x01\\x00\\x00')")
    _encode_struct(enc, typename, "msg", fielddefs, classes)
    enc.flush()
    enc.line("return bytes(out)")
    dec = _Decoder(consts)
    dec.line("if type(data) is not bytes:")
    dec.line("    data = bytes(data)")
    dec.line("pos = 4")
    _decode_struct(dec, typename, "root", fielddefs, classes)
    dec.flush()
    # Slices never fail, so a count that runs past the end of the sample would
    # silently give a short sequence or string; the offset only grows, so one
    # check at the end catches every such over-read.
    dec.line("if pos > len(data):")
    dec.line(f"    raise ValueError({typename + ': truncated sample'!r})")
    dec.line("return root")
    source = (
        "def encode(msg):\n" + "\n".join(enc.lines) + "\n\n"
        "def decode(data):\n" + "\n".join(dec.lines) + "\n"
    )
    namespace = dict(consts)
    exec(compile(source, f"<nh_dds_runtime codec {typename}>", "exec"), namespace)  # noqa: S102
    return namespace["encode"], namespace["decode"], source


# ---------------------------------------------------------------- compiled codec
# The program _cdr.c runs (its header says what each op means), from the same field
# definitions the generated codec walks; the tests run every type through both.
_OP_STRUCT, _OP_SCALAR, _OP_STRING, _OP_PRIM_SEQ, _OP_PRIM_ARR, _OP_SEQ, _OP_ARR = range(7)
_KIND = {"bool": 0, "int8": 1, "uint8": 2, "byte": 2, "char": 2, "int16": 3, "uint16": 4,
         "int32": 5, "uint32": 6, "int64": 7, "uint64": 8, "float32": 9, "float64": 10}


def program(typename: str, fielddefs: Callable[[str], tuple],
            classes: Callable[[str], type]) -> tuple | None:
    """The compiled codec's program for the type, ``(class, ops)``; None where a field
    is of a kind it does not handle (wstring): that type keeps the generated codec."""
    try:
        return _program(typename, fielddefs, classes)
    except KeyError:
        return None


def _program(typename: str, fielddefs: Callable, classes: Callable) -> tuple:
    return (classes(typename),
            tuple(_op(name, desc, fielddefs, classes)
                  for name, desc in _fields(typename, fielddefs)))


def _op(name: str | None, desc: tuple, fielddefs: Callable, classes: Callable) -> tuple:
    kind, spec = desc
    if kind == Nodetype.NAME:
        return (_OP_STRUCT, name, _program(spec, fielddefs, classes), 0)
    if kind == Nodetype.BASE:
        if spec[0] == "string":
            return (_OP_STRING, name, None, spec[1])
        return (_OP_SCALAR, name, _KIND[spec[0]], 0)  # KeyError: wstring
    elem, size = spec
    fixed = kind == Nodetype.ARRAY
    if elem[0] == Nodetype.BASE and elem[1][0] != "string":
        return (_OP_PRIM_ARR if fixed else _OP_PRIM_SEQ, name, _KIND[elem[1][0]], size)
    if elem[0] not in (Nodetype.BASE, Nodetype.NAME):
        raise KeyError(elem[0])
    return (_OP_ARR if fixed else _OP_SEQ, name, _op(None, elem, fielddefs, classes), size)


def compiled_codec(typename: str, fielddefs: Callable[[str], tuple],
                   classes: Callable[[str], type]
                   ) -> tuple[Callable[[Any], bytes], Callable[[Any], Any]] | None:
    """(encode(msg) -> bytes, decode(data) -> msg) by _cdr.c, or None (not built,
    NH_CDR=python, a field kind it does not handle)."""
    if not COMPILED:
        return None
    prog = program(typename, fielddefs, classes)
    if prog is None:
        return None
    return partial(_cdr.encode, prog), partial(_cdr.decode, prog)
