"""Fixed-step classical Runge-Kutta (RK4) with zero-order-hold inputs.

One control period ``dt`` is split into ``substeps`` equal RK4 steps of
``h = dt / substeps``.  Efforts T and the disturbance are held constant over
the whole period (zero-order hold: the controller samples every dt).  The
derivative function only ever sees the held values, never a time argument,
so there is no interpolation of the input inside the period.

State layout.  A reduced mechanical system (3)/(6) is ``xdot = R(x) v``,
``vdot = H(x)^-1 (F - c(x, v))`` and, for every system here, H, c, R and B
depend on only a few configuration coordinates; the others (positions x, y;
the angles of the symmetry group) are *cyclic*: they enter nothing and are
pure quadratures.  The integrator therefore takes

* ``ys`` - the coordinates the right-hand side reads (non-cyclic
  configuration components followed by the reduced velocities), and
* ``yc`` - the cyclic configuration components,

and ``rates(ys, args, xp)`` returns the derivatives of ``ys + yc`` in that
order.  Cyclic components are only accumulated, never formed at the stages,
which saves work without changing the RK4 result.

The components are Python floats (single state: ``xp = math``) or numpy arrays
of one common batch shape (``xp = numpy``); the arithmetic is identical
operation for operation, so a batched step reproduces a loop of single steps
to rounding of the elementary functions.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

import numpy as np

Rates = Callable[[list[Any], tuple[Any, ...], ModuleType], list[Any]]


def rk4_zoh(
    rates: Rates,
    ys: list[Any],
    yc: Sequence[Any],
    args: tuple[Any, ...],
    h: float,
    substeps: int,
    xp: ModuleType,
) -> list[Any]:
    """Advance ``ys + yc`` by ``substeps`` classical RK4 steps of size ``h``.

    k1 = f(y), k2 = f(y + h/2 k1), k3 = f(y + h/2 k2), k4 = f(y + h k3),
    y <- y + h/6 (k1 + 2 k2 + 2 k3 + k4), with the held inputs ``args``.
    Returns the new ``ys + yc`` as one list.
    """
    if xp is math:  # one state: the same operations, unrolled (see _unrolled_rk4)
        return _unrolled_rk4(len(ys), len(yc))(rates, ys, yc, args, h, substeps)
    ns = len(ys)
    h2: Any = np.array(0.5 * h)  # numpy: 0-d array operands are cheaper than Python floats
    h6: Any = np.array(h / 6.0)
    hh: Any = np.array(h)
    y = ys + yc
    for _ in range(substeps):
        s = y[:ns]
        k1 = rates(s, args, xp)
        k2 = rates(_stage(s, h2, k1), args, xp)
        k3 = rates(_stage(s, h2, k2), args, xp)
        k4 = rates(_stage(s, hh, k3), args, xp)
        y = [_combine(a, b, c, d, e, h6) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
    return y


# The batch helpers below use augmented assignment only on objects they have just
# created (h * k, c + d), so inputs are never modified.  In-place numpy operations avoid one
# allocation per operation, which is a third of the cost for 1000-sample arrays.
# The batch path broadcasts every input to the full batch shape first, so all
# derivatives have that shape and the in-place operations never need to grow.


def _stage(y: list[Any], h: Any, k: list[Any]) -> list[Any]:
    """Stage argument y + h k (componentwise, for the non-cyclic components; computed
    as h k + a, like the scalar path)."""
    out = []
    for a, b in zip(y, k, strict=False):
        t = h * b
        t += a
        out.append(t)
    return out


def _combine(a: Any, b: Any, c: Any, d: Any, e: Any, h6: Any) -> Any:
    """RK4 update a + h/6 (k1 + 2 k2 + 2 k3 + k4) for one component (the one-state
    path, :func:`unrolled_rk4_source`, writes the same operations in the same order)."""
    m = c + d
    m += m
    m += b
    m += e
    m *= h6
    m += a
    return m


# One state: generated straight-line code.  Measured reason (car kernel, 4 substeps,
# this VM): the RK4 bookkeeping written as list comprehensions over zip costs ~12 us of
# a ~22 us step in Python 3.11 (each comprehension is a function call); the same
# operations unrolled per component cost ~2.7 us, bit-identical results.  The source
# is generated per (stage size, cyclic size), i.e. once per plant model.


def unrolled_rk4_source(ns: int, nc: int) -> str:
    """Python source of the one-state RK4 for ``ns`` stage and ``nc`` cyclic components:
    the batch path's operations (``_stage``: h k + y; ``_combine``) per component."""
    n = ns + nc

    def names(prefix: str, count: int = n) -> str:
        return ", ".join(f"{prefix}{i}" for i in range(count))

    def stage(h: str, k: str) -> str:
        return ", ".join(f"{h} * {k}{i} + y{i}" for i in range(ns))

    lines = [
        "def rk4_one_state(rates, ys, yc, args, h, substeps):",
        "    h2 = 0.5 * h",
        "    h6 = h / 6.0",
        f"    {names('y')}, = (*ys, *yc)",
        "    for _ in range(substeps):",
        f"        {names('a')}, = rates([{names('y', ns)}], args, math)",
        f"        {names('b')}, = rates([{stage('h2', 'a')}], args, math)",
        f"        {names('c')}, = rates([{stage('h2', 'b')}], args, math)",
        f"        {names('d')}, = rates([{stage('h', 'c')}], args, math)",
    ]
    lines += [f"        y{i} = (((b{i} + c{i}) * 2.0 + a{i}) + d{i}) * h6 + y{i}"
              for i in range(n)]
    lines.append(f"    return [{names('y')}]")
    return "\n".join(lines) + "\n"


@functools.cache
def _unrolled_rk4(ns: int, nc: int) -> Callable[..., list[float]]:
    namespace: dict[str, Any] = {"math": math}
    exec(compile(unrolled_rk4_source(ns, nc), f"<rk4 one state {ns}+{nc}>", "exec"), namespace)
    return namespace["rk4_one_state"]
