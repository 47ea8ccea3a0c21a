"""Generate ``nh_kinematic_stabilizer/_generated_laws.py`` from ``law_expressions.py``.

    ./nh python tools/generate_laws.py            # rewrite the generated module
    ./nh python tools/generate_laws.py --check    # exit 1 if it is stale

For each law the symbolic ``w1, w2, rho`` (law_expressions.py) are staged:
every non-integer power ``P**(p/q)`` becomes a root symbol ``qk = P**(1/L)``
(L the lcm of the denominators seen for that base) with its pseudo-inverse
``iqk`` (``1/qk`` if ``qk > 0`` else 0); derivatives are taken by the chain
rule through the roots (``d qk = dP iqk**(L-1)/L``, ``d iqk = -iqk**2 d qk``),
so the generated code divides only by roots, and only through their
pseudo-inverses (law_expressions.py's conventions).  ``sympy.cse`` then
shares common subexpressions between all outputs; integer powers ``b**n``
of a symbol become products (n >= 5: from a chain of squares), faster than a
general pow in numpy and, in the scalar code, inf on overflow as in numpy
rather than Python's OverflowError (numpy's own fast square is kept for
``b**2``).  Two functions per output
set are written: ``<law>_<kind>_scalar`` (floats, ``math``) and
``<law>_<kind>_numpy`` (arrays broadcasting over leading dimensions), for the
kinds ``rho`` -> ``(rho,)`` (arguments z only), ``w`` -> ``(w1, w2)``,
``full`` -> ``(w1, w2, dw/dz row-major, dw1/dt, dw2/dt, rho, drho/dz)`` and
``rate`` (extra arguments ``m1, m2`` after z: the chained input of the measured
motion) -> ``(w1, w2, dw1/dt, dw2/dt, dw1/dz . f, dw2/dz . f, rho, drho/dz . f)``
with ``f = (m1, m2, z2 m1, .., z_{d-1} m1)`` the chained field (8)/(22): the
derivatives along the motion the stabilizer needs, contracted here so that the
chain rule is written once and shares subexpressions with the law.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "nh_kinematic_stabilizer"
TARGET = PKG / "nh_kinematic_stabilizer" / "_generated_laws.py"
sys.path.insert(0, str(PKG))

from nh_kinematic_stabilizer.law_expressions import LAWS, LawExpressions  # noqa: E402
from nh_kinematics.base import chained_field_parts  # noqa: E402

HEADER = '''"""GENERATED FILE -- DO NOT EDIT.

Written by tools/generate_laws.py from nh_kinematic_stabilizer/law_expressions.py
(sympy {version}); regenerate with ``./nh python tools/generate_laws.py``.
src/nh_kinematic_stabilizer/test/test_generated_laws.py fails when this file is stale.

Per law: ``<law>_rho_*(z...)`` -> (rho,); ``<law>_w_*(t, z..., params...)`` -> (w1, w2);
``<law>_full_*(t, z..., params...)`` -> (w1, w2, dw/dz row-major, dw1/dt, dw2/dt, rho,
drho/dz); ``<law>_rate_*(t, z..., m1, m2, params...)`` -> (w1, w2, dw1/dt, dw2/dt,
dw1/dz . f, dw2/dz . f, rho, drho/dz . f), f = (m1, m2, z2 m1, ..) the chained field
at the chained input m.  ``*_scalar`` take floats
and use math; ``*_numpy`` take arrays (or floats) broadcasting over leading dimensions.
Roots enter through their pseudo-inverses (1/q for q > 0, else 0).

Size: generated straight-line code, one function per law, kind and path; the
definitions to read are law_expressions.py's few lines.
"""

# ruff: noqa: E501
from __future__ import annotations

import math

import numpy


def _pinv(q):
    """Elementwise 1/q where q > 0, else 0."""
    return (q > 0.0) / (q + (q == 0.0))
'''


class _Staged:
    """Roots of one law: symbol, inverse symbol, staged base, lcm denominator."""

    def __init__(self) -> None:
        self.roots: list[tuple[sp.Symbol, sp.Symbol, sp.Expr, int]] = []
        self._by_base: dict[sp.Expr, int] = {}
        self._den: dict[sp.Expr, int] = {}
        self._d: dict[tuple[int, sp.Symbol], sp.Expr] = {}

    @staticmethod
    def _is_root(e: sp.Basic) -> bool:
        return bool(e.is_Pow and e.exp.is_Rational and not e.exp.is_Integer
                    and not e.base.is_number)

    def collect(self, e: sp.Expr) -> None:
        for node in sp.preorder_traversal(e):
            if self._is_root(node):
                q = int(node.exp.q)
                self._den[node.base] = math.lcm(self._den.get(node.base, 1), q)

    def rewrite(self, e: sp.Expr) -> sp.Expr:
        if self._is_root(e):
            k = self._index(e.base)
            sym, inv, _, den = self.roots[k]
            p = int(e.exp * den)
            return sym**p if p > 0 else inv ** (-p)
        if not e.args:
            return e
        return e.func(*[self.rewrite(a) for a in e.args])

    def _index(self, base: sp.Expr) -> int:
        if base not in self._by_base:
            staged = self.rewrite(base)  # inner roots first: definition order
            k = len(self.roots)
            self.roots.append((sp.Symbol(f"q{k}"), sp.Symbol(f"iq{k}"), staged,
                               self._den[base]))
            self._by_base[base] = k
        return self._by_base[base]

    def diff(self, e: sp.Expr, x: sp.Symbol) -> sp.Expr:
        """Total derivative of a staged expression by the chain rule through the roots."""
        out = sp.diff(e, x)
        for k, (sym, inv, _, _) in enumerate(self.roots):
            if e.has(sym):
                out += sp.diff(e, sym) * self._droot(k, x)
            if e.has(inv):
                out += sp.diff(e, inv) * (-(inv**2) * self._droot(k, x))
        return out

    def _droot(self, k: int, x: sp.Symbol) -> sp.Expr:
        if (k, x) not in self._d:
            _, inv, base, den = self.roots[k]
            self._d[(k, x)] = self.diff(base, x) * inv ** (den - 1) / den
        return self._d[(k, x)]


def _product(expr: sp.Pow, top: int) -> str | None:
    """``b*b*...`` for a symbol to a small power (cheaper than a general pow)."""
    n = expr.exp
    if expr.base.is_Symbol and n.is_Integer and 2 <= int(n) <= top:
        return "*".join([str(expr.base)] * int(n))
    return None


class _Scalar(PythonCodePrinter):
    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        return _product(expr, 4) or super()._print_Pow(expr, rational=rational)


class _Numpy(NumPyPrinter):
    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        # numpy squares fast itself; 3 and 4 would go through the general pow
        if expr.exp in (3, 4):
            return _product(expr, 4) or super()._print_Pow(expr, rational=rational)
        return super()._print_Pow(expr, rational=rational)


def _printers(kind: str):
    if kind == "scalar":
        return _Scalar({"standard": "python3"}), "math"
    return _Numpy({"standard": "python3"}), "numpy"


def _power_chains(exprs: list[sp.Expr]) -> tuple[dict, list[tuple[sp.Symbol, sp.Symbol]]]:
    """``b**n`` (b a symbol, n >= 5) as a product from the chain of squares
    ``b_2 = b*b, b_4 = b_2*b_2, ...``: numpy's general pow is several times slower
    than a multiplication, and a float ``**`` raises OverflowError where a product
    gives inf as numpy does.  Returns the substitution and the chain ``(square, of)``."""
    pows = {node for e in exprs for node in sp.preorder_traversal(e)
            if node.is_Pow and node.base.is_Symbol and node.exp.is_Integer
            and int(node.exp) >= 5}
    top: dict[sp.Symbol, int] = {}
    for p in pows:
        top[p.base] = max(top.get(p.base, 0), int(p.exp))
    squares: dict[tuple[sp.Symbol, int], sp.Symbol] = {}
    chains: list[tuple[sp.Symbol, sp.Symbol]] = []
    for b in sorted(top, key=str):
        prev, k = b, 2
        while k <= top[b]:
            squares[(b, k)] = sq = sp.Symbol(f"{b}_{k}")
            chains.append((sq, prev))
            prev, k = sq, 2 * k
    mapping = {}
    for p in pows:
        b, n = p.base, int(p.exp)
        mapping[p] = sp.Mul(*[squares[(b, 1 << i)] if i else b
                              for i in range(n.bit_length()) if n >> i & 1])
    return mapping, chains


def _function(name: str, law: LawExpressions, st: _Staged, outs: list[sp.Expr],
              kind: str, z_only: bool = False, inputs: tuple[sp.Symbol, ...] = ()) -> str:
    printer, mod = _printers(kind)
    nb = len(st.roots)
    reps, reduced = sp.cse([r[2] for r in st.roots] + outs, order="none",
                           symbols=sp.numbered_symbols("x"))
    bases, outs_r = reduced[:nb], reduced[nb:]
    chains: list[tuple[sp.Symbol, sp.Symbol]] = []
    mapping, chains = _power_chains([e for _, e in reps] + bases + outs_r)
    reps = [(s, e.xreplace(mapping)) for s, e in reps]
    bases = [e.xreplace(mapping) for e in bases]
    outs_r = [e.xreplace(mapping) for e in outs_r]
    nodes: dict[sp.Symbol, tuple[float, str]] = {}
    for i, (s, e) in enumerate(reps):
        nodes[s] = (i, printer.doprint(e))
    for k, (sym, inv, _, den) in enumerate(st.roots):
        b = printer.doprint(bases[k])
        root = f"{mod}.sqrt({b})" if den == 2 else f"({b}) ** (1/{den})"
        order = len(reps) + 2 * k
        nodes[sym] = (order, root)
        pinv = (f"1.0 / {sym} if {sym} > 0.0 else 0.0" if kind == "scalar"
                else f"_pinv({sym})")
        nodes[inv] = (order + 1, pinv)
    for sq, prev in chains:  # in chain order: prev is defined before sq
        nodes[sq] = (nodes[prev][0] + 1e-3 if prev in nodes else -1.0, f"{prev}*{prev}")
    deps = {s: set() for s in nodes}
    for sq, prev in chains:
        deps[sq] = {prev} & nodes.keys()
    for s, (_, _) in nodes.items():
        if s in dict(reps):
            deps[s] = dict(reps)[s].free_symbols & nodes.keys()
    for k, (sym, inv, _, _) in enumerate(st.roots):
        deps[sym] = bases[k].free_symbols & nodes.keys()
        deps[inv] = {sym}
    lines: list[str] = []
    done: set[sp.Symbol] = set()

    def emit(s: sp.Symbol) -> None:
        if s in done:
            return
        done.add(s)
        for d in sorted(deps[s], key=lambda d: (nodes[d][0], str(d))):
            emit(d)
        lines.append(f"    {s} = {nodes[s][1]}")

    for o in outs_r:
        for d in sorted(o.free_symbols & nodes.keys(), key=lambda d: (nodes[d][0], str(d))):
            emit(d)
    args = ", ".join(str(a) for a in (law.z if z_only
                                      else (law.t, *law.z, *inputs, *law.params)))
    body = "\n".join(lines)
    ret = ", ".join(printer.doprint(o) for o in outs_r)
    tail = "," if len(outs_r) == 1 else ""
    doc = f'    """{law.name}: generated, see the module docstring."""'
    return f"\n\ndef {name}({args}):\n{doc}\n{body}\n    return ({ret}{tail})\n"


def generate() -> str:
    """The text of ``_generated_laws.py``."""
    parts = [HEADER.format(version=sp.__version__)]
    for make in LAWS:
        law = make()
        st = _Staged()
        for e in (law.rho, law.w1, law.w2):
            st.collect(e)
        rho, w1, w2 = (st.rewrite(e) for e in (law.rho, law.w1, law.w2))
        full = [w1, w2]
        full += [st.diff(w, zi) for w in (w1, w2) for zi in law.z]
        full += [st.diff(w1, law.t), st.diff(w2, law.t), rho]
        full += [st.diff(rho, zi) for zi in law.z]
        # the rates along the motion: full's gradients contracted with the chained field
        m = sp.symbols("m1 m2")
        field = chained_field_parts(law.z, m)
        d = len(law.z)

        def along(grad: list[sp.Expr], field: list[sp.Expr] = field) -> sp.Expr:
            return sp.Add(*(g * f for g, f in zip(grad, field, strict=True)))

        rate = [w1, w2, full[2 + 2 * d], full[3 + 2 * d], along(full[2 : 2 + d]),
                along(full[2 + d : 2 + 2 * d]), rho, along(full[5 + 2 * d :])]
        for kind in ("scalar", "numpy"):
            parts.append(_function(f"{law.name}_rho_{kind}", law, st, [rho], kind, z_only=True))
            parts.append(_function(f"{law.name}_w_{kind}", law, st, [w1, w2], kind))
            parts.append(_function(f"{law.name}_full_{kind}", law, st, full, kind))
            parts.append(_function(f"{law.name}_rate_{kind}", law, st, rate, kind, inputs=m))
    return "".join(parts)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the file is stale")
    args = ap.parse_args(argv)
    text = generate()
    if args.check:
        stale = not TARGET.exists() or TARGET.read_text() != text
        print(f"{TARGET.relative_to(ROOT)}: {'STALE' if stale else 'up to date'}")
        return 1 if stale else 0
    TARGET.write_text(text)
    print(f"wrote {TARGET.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
