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

import math
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np

Rates = Callable[[list[Any], tuple[Any, ...], ModuleType], list[Any]]


def rk4_zoh(
    rates: Rates,
    ys: list[Any],
    yc: list[Any],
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
    ns = len(ys)
    h2: Any = 0.5 * h
    h6: Any = h / 6.0
    hh: Any = h
    y = ys + yc
    if xp is math:  # one state: the same operations, in comprehensions (no helper calls)
        for _ in range(substeps):
            s = y[:ns]
            k1 = rates(s, args, xp)
            k2 = rates([h2 * b + a for a, b in zip(s, k1, strict=False)], args, xp)
            k3 = rates([h2 * b + a for a, b in zip(s, k2, strict=False)], args, xp)
            k4 = rates([hh * b + a for a, b in zip(s, k3, strict=False)], args, xp)
            y = [(((c + d) * 2.0 + b) + e) * h6 + a
                 for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
        return y
    # numpy: 0-d array operands are cheaper than Python floats
    h2, h6, hh = np.array(h2), np.array(h6), np.array(hh)
    for _ in range(substeps):
        s = y[:ns]
        k1 = rates(s, args, xp)
        k2 = rates(_stage(s, h2, k1), args, xp)
        k3 = rates(_stage(s, h2, k2), args, xp)
        k4 = rates(_stage(s, hh, k3), args, xp)
        y = [_combine(a, b, c, d, e, h6) for a, b, c, d, e in zip(y, k1, k2, k3, k4, strict=True)]
    return y


# The helpers below use augmented assignment only on objects they have just
# created (h * k, c + d), so inputs are never modified; for Python floats the
# same statements simply rebind.  In-place numpy operations avoid one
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
    """RK4 update a + h/6 (k1 + 2 k2 + 2 k3 + k4) for one component (the scalar path
    above writes the same operations in the same order)."""
    m = c + d
    m += m
    m += b
    m += e
    m *= h6
    m += a
    return m
