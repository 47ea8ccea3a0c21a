"""Symbolic definitions of the chained-form laws (laws.py's module docstring).

Each law is written ONCE here, as sympy expressions for ``w1``, ``w2`` and
``rho`` in the time ``t``, the chained coordinates ``z`` and the law's
parameters; ``tools/generate_laws.py`` derives the Jacobians from them
(``sympy.diff``), eliminates common subexpressions (``sympy.cse``) and
writes ``_generated_laws.py`` (a scalar ``math`` function and a batched numpy
function per law).  Used only by the generator and its test: nothing imports
sympy at run time.

Conventions the generator relies on:

* non-integer powers ``P**(p/q)`` (roots: rho, rbar, ``|w1|_d``) are the
  only non-smooth operations; their bases are non-negative;
* a root's reciprocal is its pseudo-inverse (``1/Q`` if ``Q > 0``, else 0),
  so at ``z = 0`` exactly a rho-law returns ``w = 0`` and the Jacobian of its
  smooth linear part (the terms without a root), and 0/0 quotients vanish
  (``d|w1|_d`` where ``|w1|_d = 0``, ``d rbar`` where rbar = 0 with delta = 0).
"""

from __future__ import annotations

from typing import NamedTuple

import sympy as sp


class LawExpressions(NamedTuple):
    """One law: its symbols (in the generated functions' argument order) and formulas."""

    name: str
    t: sp.Symbol
    z: tuple[sp.Symbol, ...]
    params: tuple[sp.Symbol, ...]
    w1: sp.Expr
    w2: sp.Expr
    rho: sp.Expr


def _z(d: int) -> tuple[sp.Symbol, ...]:
    return sp.symbols(f"z1:{d + 1}")


def _rho3(z1: sp.Symbol, z2: sp.Symbol, z3: sp.Symbol) -> sp.Expr:
    """Homogeneous norm for the dilation (1, 1, 2)."""
    return (z1**4 + z2**4 + z3**2) ** sp.Rational(1, 4)


def smooth_time_varying() -> LawExpressions:
    """Law (9): ``w1 = -z1 + z3 cos t,  w2 = -z2 + z3^2 sin t``."""
    t = sp.Symbol("t")
    z1, z2, z3 = z = _z(3)
    return LawExpressions(
        "smooth_time_varying", t, z, (),
        w1=-z1 + z3 * sp.cos(t),
        w2=-z2 + z3**2 * sp.sin(t),
        rho=_rho3(z1, z2, z3),
    )


def rho_exponential() -> LawExpressions:
    """Law (10): ``w1 = -z1 + (z3/rho) cos t,  w2 = -z2 + (z3^2/rho^3) sin t``."""
    t = sp.Symbol("t")
    z1, z2, z3 = z = _z(3)
    rho = _rho3(z1, z2, z3)
    return LawExpressions(
        "rho_exponential", t, z, (),
        w1=-z1 + z3 / rho * sp.cos(t),
        w2=-z2 + z3**2 / rho**3 * sp.sin(t),
        rho=rho,
    )


def rho_exponential_4() -> LawExpressions:
    """Four-state law: ``rho = (z1^12 + z2^12 + z3^6 + z4^4)^(1/12)``,
    ``rbar = (z2^12 + z3^6 + z4^4 + delta^12 rho^12)^(1/12)``,
    ``|w1|_d = sqrt(w1^2 + delta^2 rho^2)``,
    ``w1 = -k1 z1 + alpha rbar sin(omega t)``,
    ``w2 = -k2 |w1|_d z2/rho - k3 w1 z3/rho^2 - k4 |w1|_d z4/rho^3``."""
    t = sp.Symbol("t")
    z1, z2, z3, z4 = z = _z(4)
    params = k1, alpha, omega, k2, k3, k4, delta = sp.symbols(
        "k1 alpha omega k2 k3 k4 delta")
    rho = (z1**12 + z2**12 + z3**6 + z4**4) ** sp.Rational(1, 12)
    rbar = (z2**12 + z3**6 + z4**4 + delta**12 * rho**12) ** sp.Rational(1, 12)
    w1 = -k1 * z1 + alpha * rbar * sp.sin(omega * t)
    aw1 = sp.sqrt(w1**2 + delta**2 * rho**2)
    w2 = -k2 * aw1 * z2 / rho - k3 * w1 * z3 / rho**2 - k4 * aw1 * z4 / rho**3
    return LawExpressions("rho_exponential_4", t, z, params, w1=w1, w2=w2, rho=rho)


#: every law, in the order the generated module lists them
LAWS = (smooth_time_varying, rho_exponential, rho_exponential_4)

__all__ = ["LAWS", "LawExpressions", "rho_exponential", "rho_exponential_4",
           "smooth_time_varying"]
