"""Common interface of the four true reduced models.

Every system is written in the paper's reduced form (3)/(6)

    xdot = R(x) v,          F = H(x) vdot + Vcc(x, v) v + G(x),

with H = R^T H* R, Vcc = R^T (H* Rdot + V*cc R), G = R^T G* (= 0 here: no
gravity in any of the four models) and F = B(x) T + F_d, where F_d is the
reduced generalized force of the disturbance.  V*cc is the Christoffel
(Coriolis) matrix of the full inertia H*,

    V*cc_ij = sum_k 1/2 (dH*_ij/dx_k + dH*_ik/dx_j - dH*_jk/dx_i) xdot_k,

the choice for which Hdot* = V*cc + V*cc^T; Lemma 1 then gives
Hdot = Vcc + Vcc^T for the reduced model (Rdot^T H* R + R^T H* Rdot +
R^T Hdot* R = Vcc + Vcc^T by direct expansion).

A subclass provides two views of the same dynamics:

* batched numpy matrices (``full_inertia``, ``constraint_map``,
  ``reduced_inertia``, ``coriolis_matrix``, ``coriolis``, ``actuator_map``,
  ``disturbance_map``) for analysis, controllers' baselines and tests;
* an integration kernel (``prepare`` + ``rates``) that evaluates
  ``xdot = R v`` and ``vdot = H^-1 (F - c)`` in simplified closed form on
  components that are either Python floats (``xp = math``; fast single-state
  steps) or numpy arrays (``xp = numpy``; batches).  The tests check the
  kernel against ``solve(H, B T + F_d - c)`` built from the matrices.

Kernel convention: augmented assignments (``g *= u``) are applied only to
temporaries the kernel has just created, never to its inputs or constants;
for floats they rebind, for arrays they save an allocation (about a third of
the cost of an operation on 1000 samples).  The batch path passes inputs
already broadcast to the full batch shape, so in-place results never grow.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from .params import _Params

Array = NDArray[np.float64]


class ReducedModel(ABC):
    """True reduced dynamics of one system (the only place masses appear)."""

    name: ClassVar[str]
    config_names: ClassVar[tuple[str, ...]]
    velocity_names: ClassVar[tuple[str, ...]]
    actuator_names: ClassVar[tuple[str, ...]]
    disturbance_names: ClassVar[tuple[str, ...]]
    #: configuration indices that the right-hand side depends on
    active: ClassVar[tuple[int, ...]]
    #: configuration indices that are cyclic (pure quadratures of R v)
    cyclic: ClassVar[tuple[int, ...]]
    #: True for the systems whose constraint is a conserved momentum
    symmetric: ClassVar[bool]

    def __init__(self, params: _Params) -> None:
        self.params = params
        self.n = len(self.config_names)
        self.r = len(self.velocity_names)
        self.p = len(self.actuator_names)
        self.q = len(self.disturbance_names)
        order = self.active + self.cyclic
        #: position in ``active + cyclic`` of each configuration component
        self.config_perm: tuple[int, ...] = tuple(order.index(i) for i in range(self.n))

    # ------------------------------------------------------------------ matrices
    @abstractmethod
    def full_inertia(self, x: Array) -> Array:
        """H*(x)[..., n, n]: inertia of the unreduced model in coordinates x."""

    @abstractmethod
    def constraint_map(self, x: Array) -> Array:
        """R(x)[..., n, r] with xdot = R(x) v (annihilates the constraints)."""

    @abstractmethod
    def reduced_inertia(self, x: Array) -> Array:
        """H(x)[..., r, r] = R^T H* R (symmetric positive definite)."""

    @abstractmethod
    def coriolis_matrix(self, x: Array, v: Array) -> Array:
        """Vcc(x, v)[..., r, r] = R^T (H* Rdot + V*cc R), linear in v."""

    def coriolis(self, x: Array, v: Array) -> Array:
        """c(x, v)[..., r] = Vcc(x, v) v = D(x)[v v] (quadratic in v)."""
        return np.einsum("...ij,...j->...i", self.coriolis_matrix(x, v), v)

    def gravity(self, x: Array) -> Array:
        """G(x)[..., r] = R^T G*(x); zero for all four systems (no gravity)."""
        return np.zeros(np.shape(x)[:-1] + (self.r,))

    @abstractmethod
    def actuator_map(self, x: Array) -> Array:
        """B(x)[..., r, p] with reduced force F = B(x) T."""

    @abstractmethod
    def disturbance_map(self, x: Array) -> Array:
        """E(x)[..., r, q] with reduced disturbance force F_d = E(x) d."""

    def kinetic_energy(self, x: Array, v: Array) -> Array:
        """KE = 1/2 v^T H(x) v (= 1/2 xdot^T H* xdot with xdot = R v)."""
        H = self.reduced_inertia(x)
        return 0.5 * np.einsum("...i,...ij,...j->...", v, H, v)

    def momentum(self, x: Array, v: Array) -> Array:
        """Conserved momentum of the symmetric systems (zero on the model's level set)."""
        raise NotImplementedError(f"{self.name}: no conserved momentum (explicit constraints)")

    # ------------------------------------------------------------------ domain
    def domain_error(self, x: Array) -> str | None:
        """Message if some state in the batch is outside the model's domain, else None."""
        return None

    def domain_error_scalar(self, xs: list[float]) -> str | None:
        """Single-state (list of floats) version of :meth:`domain_error`."""
        return None

    # ------------------------------------------------------------------ kernel
    @abstractmethod
    def prepare(self, T: list[Any], d: list[Any] | None) -> tuple[Any, ...]:
        """Fold the held efforts (and disturbance) into constants for ``rates``."""

    @abstractmethod
    def rates(self, ys: list[Any], args: tuple[Any, ...], xp: ModuleType) -> list[Any]:
        """Derivatives of ``[x_active..., v...] + [x_cyclic...]`` (see integrator)."""


def kernel_constants(*values: float) -> dict[ModuleType, tuple[Any, ...]]:
    """The same constants as Python floats (for ``math``) and 0-d arrays (for numpy).

    numpy multiplies an array by a 0-d array faster than by a Python float
    (no per-call scalar conversion); with a few dozen operations per kernel
    call this is a measurable part of a batched step.  The values are equal, so
    both paths compute the same numbers.
    """
    floats = tuple(float(v) for v in values)
    return {math: floats, np: tuple(np.array(v) for v in floats)}


def half_angle_sincos(th: Any, xp: ModuleType, half: Any, one: Any, two: Any) -> tuple[Any, Any]:
    """(sin th, cos th) from one tangent: t = tan(th/2), q = 2/(1+t^2),
    sin = t q, cos = q - 1 (= (1-t^2)/(1+t^2)).

    Valid for every finite th (at th = pi, t is about 1e16 and the formulas
    still give sin ~ 2/t, cos = -1); absolute error about 3e-16, like sin/cos.
    numpy's float64 tan is about 3x cheaper than sin + cos on this build, and
    the kernels need both.  ``half``, ``one``, ``two`` come from
    :func:`kernel_constants` so the numpy path avoids Python-float operands.
    """
    t = xp.tan(th * half)
    q = t * t
    q += one
    q = two / q
    return t * q, q - one


def stack_matrix(rows: list[list[Any]], shape: tuple[int, ...]) -> Array:
    """Assemble ``[..., len(rows), len(rows[0])]`` from entries (arrays or scalars)."""
    out = np.empty(shape + (len(rows), len(rows[0])))
    for i, row in enumerate(rows):
        for j, entry in enumerate(row):
            out[..., i, j] = entry
    return out
