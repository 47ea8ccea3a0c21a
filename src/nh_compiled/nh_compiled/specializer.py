"""One-state code made into numba functions, without restating it: the builder of the
nodes' compiled cores (``core: compiled``: :mod:`nh_kinematic_stabilizer.compiled_core`,
:mod:`nh_plant.compiled_core`), of the experiments' compiled engine
(:mod:`nh_experiments.compiled`) and of the kernel bench.

:class:`Specializer` takes a bound method or a module function of the project (the
chart and chained form of ``nh_kinematics``, the stabilizer's law rates and blend, the
generated laws, B^-1, the plant model's ``prepare``, ``rates`` and domain check) or
generated source (the integrator's unrolled RK4, law (12)'s unrolled update), parses
it, and rewrites it for numba: ``self`` attributes and module constants become
constants, the ``xp`` module argument becomes ``math``, function-valued arguments are
bound, lists become tuples, a NamedTuple a tuple display, and the branches that pick the
one-state path (``type(z) is float``, ``np.ndim(q) == 0``, zero-argument parameter
queries of ``self``) are decided. Every callee it reaches is specialized once. A
non-constant attribute raises rather than miscompiling.

The specializations, their constants written as literals, make one module
(:class:`~nh_compiled.module_cache.CompiledModule`). In a cache directory it is a
file named by the hash of its text, so numba's own disk cache keeps its machine code: a
process that builds the same module again loads it (about a second) instead of
compiling it (5-15 s for a closed loop; ``results/perf.md``).

Why our own (measured reason): numba compiles functions, not objects: the nodes'
methods read their parameters from ``self`` and take the array module as an argument,
so that one source serves one state (floats, ``math``) and batches (numpy). Rewriting
them per configuration keeps that single source; a hand-written numba copy of each
formula is what the project rules out.
"""

from __future__ import annotations

import ast
import inspect
import math
import sys
import textwrap
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from types import FunctionType, MethodType, ModuleType
from typing import Any, Literal, NamedTuple, TypeAlias

import numpy as np

from .module_cache import CompiledModule, cache_dir, require_numba

_CONSTANT_TYPES = (int, float, bool, type(None))


def _is_constant(value: Any) -> bool:
    if isinstance(value, _CONSTANT_TYPES) or isinstance(value, np.floating):
        return True
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return True
    return isinstance(value, tuple) and all(_is_constant(v) for v in value)


def _plain(value: Any) -> Any:
    """A constant as Python floats and tuples (0-d arrays and numpy scalars as floats)."""
    if isinstance(value, tuple):
        return tuple(_plain(v) for v in value)
    if isinstance(value, np.ndarray | np.floating):
        return float(value)
    return value


class Specializer:
    """Plain numba-compiled functions from bound methods and module functions (module
    docstring). ``function(f)`` returns the name of ``f``'s specialization in the module
    :meth:`build` makes of them all; every callee it reaches is specialized once."""

    def __init__(self) -> None:
        self._constants: list[str] = []  # "name = literal" lines of the module
        self._imports: set[str] = {"math"}
        self._defs: list[str] = []  # the numba functions, decorated
        self._names: dict[tuple[Any, ...], str] = {}  # (id(owner), qualname, bound) -> name
        self._keep: list[Any] = []  # objects whose id() is in a key: kept alive
        self._count = 0  # names made (their suffix)

    def _new_name(self, base: str) -> str:
        self._count += 1
        return f"{base.lstrip('_')}_{self._count}"

    def constant(self, value: Any) -> str:
        name = self._new_name("_c")
        self._constants.append(f"{name} = {_literal(_plain(value))}")
        return name

    def constant_function(self, fn: Callable[..., Any]) -> str:
        """A function fixed at specialization: a ``math`` builtin, or specialized."""
        if isinstance(fn, FunctionType | MethodType):
            return self.function(fn)
        module = getattr(fn, "__module__", None)
        if module is None or getattr(sys.modules.get(module), fn.__name__, None) is not fn:
            raise TypeError(f"{fn!r} has no importable name: it cannot be compiled in")
        self._imports.add(module)
        name = self._new_name("_f")
        self._constants.append(f"{name} = {module}.{fn.__name__}")
        return name

    def function(self, fn: Callable[..., Any], bound: dict[int, Any] | None = None,
                 predicate: bool = False) -> str:
        """The name of ``fn``'s specialization (a bound method or a plain function) in
        the module :meth:`build` makes; ``bound``: parameters (by position, after
        ``self``) fixed to a function, such as ``math.atan`` passed where numpy's would
        be for a batch. ``predicate``: ``fn`` returns None or a message (a domain
        check); compiled, it returns whether it would give a message."""
        owner = fn.__self__ if isinstance(fn, MethodType) else None
        func = fn.__func__ if isinstance(fn, MethodType) else fn
        bound = bound or {}
        key = (id(owner), func.__qualname__, tuple((i, id(v)) for i, v in sorted(bound.items())),
               predicate)
        if key in self._names:
            return self._names[key]
        self._keep.extend([owner, *bound.values()])
        name = self._names[key] = self._new_name(func.__name__)
        tree = ast.parse(textwrap.dedent(inspect.getsource(func))).body[0]
        assert isinstance(tree, ast.FunctionDef), func
        fdef = _Rewrite(self, owner, func.__globals__, bound, predicate).specialize(tree, name)
        self.define(ast.unparse(fdef))
        return name

    def source(self, text: str, bound: dict[int, Any] | None = None) -> str:
        """The name of the specialization of the (first) function generated as ``text``
        (the integrator's unrolled RK4, law (12)'s unrolled update), made like
        :meth:`function`."""
        tree = ast.parse(text).body[0]
        assert isinstance(tree, ast.FunctionDef)
        name = self._new_name(tree.name)
        self._keep.extend((bound or {}).values())
        fdef = _Rewrite(self, None, {"math": math}, bound or {}).specialize(tree, name)
        self.define(ast.unparse(fdef))
        return name

    def define(self, source: str, parallel: bool = False) -> None:
        """Add ``source`` (one function, using the names made so far) to the module, to
        be numba-compiled: with numpy's error model (1/0 gives inf: a step that fails
        shows as non-finite), or ``parallel`` (``prange`` loops, numba's own model)."""
        options = "parallel=True" if parallel else 'error_model="numpy"'
        self._defs.append(f"@numba.njit({options}, cache=CACHE)\n{source.strip()}\n")

    def text(self, title: str) -> str:
        """The module's source: its imports, constants and decorated functions."""
        imports = "".join(f"import {m}\n" for m in sorted(self._imports | {"numba"}))
        return (f'"""{title}: generated by nh_compiled.specializer (do not edit; the '
                f'file is named by the hash of this text)."""\n\n{imports}'
                "from numba import prange\n\nCACHE = True\n"
                + "".join(f"{c}\n" for c in self._constants) + "\n\n"
                + "\n\n".join(self._defs))

    def build(self, title: str, cache_dir: Path | None = None) -> CompiledModule:
        """The functions as one module (:class:`CompiledModule`): a file in
        ``cache_dir``, whose machine code numba keeps beside it, or (None) in memory."""
        return CompiledModule(self.text(title), cache_dir)


#: ``cache`` of :func:`core_function`: the default disk cache (``module_cache.cache_dir``,
#: resolved when the core is built, so ``NH_CACHE_DIR`` is read then)
DEFAULT_CACHE: Literal["default"] = "default"
#: where a core's machine code is kept: a directory, None (this process only) or the default
CacheChoice: TypeAlias = Path | None | Literal["default"]


class CoreFunction(NamedTuple):
    """A node core's compiled function (:func:`core_function`) and how it was built."""

    fn: Callable[..., Any]
    loaded_from_cache: bool
    build_s: float


def numbered(prefix: str, count: int) -> list[str]:
    """``prefix0, prefix1, ...``: the names of a generated function's scalar arguments."""
    return [f"{prefix}{j}" for j in range(count)]


def unpacked(array: str, size: int) -> str:
    """``array[0], array[1], ...``: a vector argument's elements, in generated source."""
    return ", ".join(f"{array}[{j}]" for j in range(size))


def core_function(make_sources: Callable[[Specializer], Iterable[str]], title: str,
                  name: str, example_args: tuple[Any, ...],
                  cache: CacheChoice = DEFAULT_CACHE) -> CoreFunction:
    """What a node's compiled core (``core: compiled``) calls in its control loop: the
    functions ``make_sources(spec)`` generates made one module (in ``cache``, a
    directory, None for this process only, or the default), function ``name`` compiled
    for the types of ``example_args`` or loaded from numba's disk cache -- at start-up --
    and then closed to other types, so that an argument of another type (a strided
    view, a read-only array) raises TypeError instead of compiling in the loop.
    ImportError without numba."""
    require_numba("core: compiled", "core: python")
    t0 = time.perf_counter()
    spec = Specializer()
    for source in make_sources(spec):
        spec.define(source)
    module = spec.build(title, cache_dir() if cache == DEFAULT_CACHE else cache)
    fn = module.ready(name, example_args)
    fn.disable_compile()
    return CoreFunction(fn, bool(module.loaded_from_cache), time.perf_counter() - t0)


def _literal(value: Any) -> str:
    """Python source for a constant (floats exactly: repr round-trips; inf and nan by
    name)."""
    if isinstance(value, tuple):
        return f"({''.join(_literal(v) + ', ' for v in value)})"
    if isinstance(value, float) and not math.isfinite(value):
        return "math.nan" if math.isnan(value) else ("math.inf" if value > 0 else "-math.inf")
    return repr(value)


class _Rewrite(ast.NodeTransformer):
    """One function's specialization (see :class:`Specializer`)."""

    def __init__(self, spec: Specializer, owner: Any, globals_: dict[str, Any],
                 bound: dict[int, Any], predicate: bool = False) -> None:
        self.spec, self.owner, self.globals, self.bound = spec, owner, globals_, bound
        self.predicate = predicate
        self.modules: set[str] = set()  # parameter names that carry the xp module
        self.renamed: dict[str, str] = {}  # bound parameters -> their namespace names
        self.local: set[str] = set()  # names the function binds (never module constants)

    def specialize(self, fdef: ast.FunctionDef, name: str) -> ast.FunctionDef:
        args = fdef.args
        self.local = {a.arg for a in (*args.args, *args.kwonlyargs)} | {
            n.id for n in ast.walk(fdef) if isinstance(n, ast.Name)
            and isinstance(n.ctx, ast.Store)}
        params = [a for a in args.args if a.arg != "self"]
        self.modules = {a.arg for a in params if a.arg == "xp"}
        for i, value in self.bound.items():
            self.renamed[params[i].arg] = self.spec.constant_function(value)
        args.args = [a for a in params if a.arg not in self.modules
                     and a.arg not in self.renamed]
        args.kwonlyargs, args.kw_defaults = [], []
        for a in args.args:
            a.annotation = None
        fdef.returns, fdef.decorator_list, fdef.name = None, [], name
        body = fdef.body
        if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
            body = body[1:]  # the docstring
        fdef.body = self._block(body) or [ast.Pass()]
        return ast.fix_missing_locations(fdef)

    # ------------------------------------------------------------- evaluation
    def _value(self, node: ast.AST) -> tuple[bool, Any]:
        """(True, value) if ``node`` is a chain of ``self`` attributes / subscripts by
        the module argument or constants, known now; else (False, None)."""
        if isinstance(node, ast.Name):
            if node.id == "self" and self.owner is not None:
                return True, self.owner
            if node.id in self.modules:
                return True, math
            if isinstance(self.globals.get(node.id), ModuleType):
                return True, self.globals[node.id]
            return False, None
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and isinstance(
                node.ops[0], ast.Is | ast.IsNot):
            ok, a = self._value(node.left)
            ok2, b = self._value(node.comparators[0])
            if ok and ok2:
                return True, (a is b) == isinstance(node.ops[0], ast.Is)
            return False, None
        if isinstance(node, ast.Constant):
            return True, node.value
        if isinstance(node, ast.Attribute):
            ok, base = self._value(node.value)
            if ok and not isinstance(base, ModuleType):
                return True, getattr(base, node.attr)
            return False, None
        if isinstance(node, ast.Subscript):
            ok, base = self._value(node.value)
            ok2, key = self._value(node.slice)
            if ok and ok2 and not isinstance(base, ModuleType):
                return True, base[key]
        return False, None

    def _decided(self, node: ast.AST) -> bool | None:
        """The one-state path's answer to a test, where it is fixed: ``type(a) is float``
        (chains of ``is``), ``np.ndim(a) == 0``; constants; ``and`` / ``or`` / ``not``."""
        if isinstance(node, ast.Constant):
            return bool(node.value)
        if isinstance(node, ast.Compare):
            calls = [node.left, *node.comparators]
            if all(isinstance(o, ast.Is) for o in node.ops) and all(
                    _is_call(c, "type") or (isinstance(c, ast.Name) and c.id == "float")
                    for c in calls) and any(_is_call(c, "type") for c in calls):
                return True
            if (len(node.ops) == 1 and isinstance(node.ops[0], ast.Eq)
                    and _is_call(node.left, "ndim")
                    and isinstance(node.comparators[0], ast.Constant)):
                return node.comparators[0].value == 0
            ok, value = self._value(node)
            if ok:
                return bool(value)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            inner = self._decided(node.operand)
            return None if inner is None else not inner
        if isinstance(node, ast.BoolOp):
            parts = [self._decided(v) for v in node.values]
            if isinstance(node.op, ast.And):
                if False in parts:
                    return False
                return True if all(p is True for p in parts) else None
            if True in parts:
                return True
            return False if all(p is False for p in parts) else None
        if isinstance(node, ast.Call) and not node.args and not node.keywords:
            ok, fn = self._value(node.func)  # a parameter query of self: ask it now
            if ok and isinstance(fn, MethodType):
                value = fn()
                if isinstance(value, bool):
                    return value
        if isinstance(node, ast.Call) and _is_call(node, "isfinite"):
            ok, value = self._value(node.args[0])
            if ok and _is_constant(value):
                return math.isfinite(value)
        return None

    def _simplify_test(self, node: ast.expr) -> ast.expr:
        """Drop the decided operands of an ``and`` / ``or`` (``type(r) is float and
        r >= eps`` -> ``r >= eps``)."""
        if isinstance(node, ast.BoolOp):
            keep = [v for v in node.values if self._decided(v) is None]
            keep = [self._simplify_test(v) for v in keep]
            return keep[0] if len(keep) == 1 else ast.BoolOp(node.op, keep)
        return self.visit(node)

    # ------------------------------------------------------------- statements
    def _block(self, stmts: list[ast.stmt]) -> list[ast.stmt]:
        out: list[ast.stmt] = []
        for stmt in stmts:
            if isinstance(stmt, ast.If):
                decided = self._decided(stmt.test)
                if decided is not None:
                    out.extend(self._block(stmt.body if decided else stmt.orelse))
                    if decided and _ends(stmt.body):
                        return out
                    continue
                stmt.test = self._simplify_test(stmt.test)
                stmt.body = self._block(stmt.body) or [ast.Pass()]
                stmt.orelse = self._block(stmt.orelse)
                out.append(stmt)
                continue
            if isinstance(stmt, ast.Try):  # the one-state path's body, without handlers
                out.extend(self._block(stmt.body))
                continue
            new = self.visit(stmt)
            out.append(new)
            if isinstance(new, ast.Return | ast.Raise):
                return out
        return out

    def visit_IfExp(self, node: ast.IfExp) -> ast.AST:
        decided = self._decided(node.test)
        if decided is not None:
            return self.visit(node.body if decided else node.orelse)
        node.test = self._simplify_test(node.test)
        return self.generic_visit(node)

    def visit_Return(self, node: ast.Return) -> ast.AST:
        if self.predicate:  # a message or None -> whether there is a message
            none = node.value is None or (isinstance(node.value, ast.Constant)
                                          and node.value.value is None)
            return ast.Return(ast.Constant(not none))
        if isinstance(node.value, ast.List):  # numba returns tuples without a list
            node.value = ast.Tuple(node.value.elts, ast.Load())
        return self.generic_visit(node)

    # ------------------------------------------------------------ expressions
    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        if isinstance(node.value, ast.Name) and node.value.id in self.modules:
            return ast.Attribute(ast.Name("math", ast.Load()), node.attr, ast.Load())
        ok, value = self._value(node)
        if ok:
            if _is_constant(value):
                return ast.Name(self.spec.constant(value), ast.Load())
            raise TypeError(f"{ast.unparse(node)} is {type(value).__name__}, not a constant")
        return self.generic_visit(node)

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        ok, value = self._value(node)
        if ok and _is_constant(value):
            return ast.Name(self.spec.constant(value), ast.Load())
        return self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> ast.AST:
        callee = None
        ok, value = self._value(node.func)
        if ok and callable(value):
            callee = value
        elif isinstance(node.func, ast.Name) and node.func.id not in self.modules:
            target = self.globals.get(node.func.id)
            if isinstance(target, FunctionType) and target.__module__.startswith("nh_"):
                callee = target
            elif isinstance(target, type) and target.__module__.startswith("nh_"):
                # a NamedTuple (ChainedParts): compiled as a plain tuple of its fields
                return ast.Tuple([self.visit(a) for a in node.args], ast.Load())
        args = [a for a in node.args if not (isinstance(a, ast.Name) and (
            a.id in self.modules or isinstance(self.globals.get(a.id), ModuleType)))]
        bound: dict[int, Any] = {}
        if callee is not None:  # arguments known to be functions fix the callee's parameter
            for i, a in enumerate(args):
                ok, value = self._value(a)
                if ok and callable(value) and not isinstance(value, type):
                    bound[i] = value
        node.args = [self.visit(a) for i, a in enumerate(args) if i not in bound]
        node.keywords = [self.visit(k) for k in node.keywords]
        if callee is not None:
            node.func = ast.Name(self.spec.function(callee, bound), ast.Load())
        else:
            node.func = self.visit(node.func)
        return node

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in self.renamed:
            return ast.Name(self.renamed[node.id], ast.Load())
        if node.id not in self.local and isinstance(node.ctx, ast.Load):
            value = self.globals.get(node.id)  # a module constant (R_MIN, _HALF_PI)
            if value is not None and _is_constant(value):
                return ast.Name(self.spec.constant(value), ast.Load())
        return node

    def visit_List(self, node: ast.List) -> ast.AST:
        if isinstance(node.ctx, ast.Load):
            return ast.Tuple([self.visit(e) for e in node.elts], ast.Load())
        return self.generic_visit(node)


def _is_call(node: ast.AST, name: str) -> bool:
    if not isinstance(node, ast.Call):
        return False
    f = node.func
    return (isinstance(f, ast.Name) and f.id == name) or (
        isinstance(f, ast.Attribute) and f.attr == name)


def _ends(body: list[ast.stmt]) -> bool:
    return bool(body) and isinstance(body[-1], ast.Return | ast.Raise)
