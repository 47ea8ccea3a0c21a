"""Kinematic feedback laws for the chained form ``z1' = w1, z2' = w2, z3' = z2 w1
(, z4' = z3 w1)`` behind one interface (:class:`ChainedLaw`).

* ``smooth_time_varying`` -- Teel-Murray-Walsh law (9), smooth, slow:
  ``w1 = -z1 + z3 cos t,  w2 = -z2 + z3^2 sin t``.
* ``rho_exponential`` -- M'Closkey-Murray law (10), dilation (1, 1, 2):
  ``w1 = -z1 + (z3/rho) cos t,  w2 = -z2 + (z3^2/rho^3) sin t``,
  ``rho = (z1^4 + z2^4 + z3^2)^(1/4)``.
* ``rho_exponential_4`` -- four chained states (car), dilation (1, 1, 2, 3),
  ``rho = (z1^12 + z2^12 + z3^6 + z4^4)^(1/12)``,
  ``rbar = (z2^12 + z3^6 + z4^4 + delta^12 rho^12)^(1/12)``,
  ``|w1|_d = sqrt(w1^2 + delta^2 rho^2)``:
  ``w1 = -k1 z1 + alpha rbar sin(omega t)``,
  ``w2 = -k2 |w1|_d z2/rho - k3 w1 z3/rho^2 - k4 |w1|_d z4/rho^3``.
  omega (default 1) is the sinusoid's frequency; with delta = 0 the
  stabilizer's time scale a (``w_a(t, z) = a w(a t, z)``) is the same law
  with ``(a k1, a alpha, a omega)`` (with delta > 0 the regulariser
  ``delta rho`` of ``|w1|_d`` is not scaled, so slow members are softer).
  Per-start omega lets one batch hold laws of several time scales (the car
  law search, ``nh_experiments.car_law``).
  With delta = 0 this is the candidate of design/method.md; delta > 0
  (default 0.1) makes it smooth away from z = 0 (|w1| has a kink where
  w1 = 0, and rbar one on z2 = z3 = z4 = 0), which Theorem 1 needs for a
  differentiable v_d.  ``s^3 + k2 s^2 + k3 s + k4`` must be Hurwitz: for
  w1 > 0 the (z2, z3, z4) loop is a triple integrator in the time
  ``tau = int w1 dt`` with that homogeneous feedback, and the signs flip
  consistently when w1 < 0.

Homogeneity: each rho-exponential law is a degree-one function of the
dilation, ``w(t, Delta_l z) = l w(t, z)``, so the closed loop
``f = w1 g1 + w2 g2`` is a degree-zero vector field, ``f(Delta_l z) =
Delta_l f(z)``: trajectories from dilated starts are dilated trajectories and
rho decays at one exponential rate from every scale.

Each formula is written once, symbolically, in ``law_expressions.py``;
``tools/generate_laws.py`` derives w, dw/dz, dw/dt, rho and drho/dz from it, and
their contractions with the chained field (the rates along a motion, what the
stabilizer's vdot_d needs: ``_rate_parts``) (sympy.diff, sympy.cse) into
``_generated_laws.py`` (committed; no sympy at run time): a numpy function per
law, vectorised over leading batch dimensions (``t`` a scalar or broadcasting
against them), and a ``math`` function used for one state (z of shape [d],
scalar t), the stabilizer node's hot path.  At ``z = 0`` exactly the rho-laws
return ``w = 0`` and the Jacobian of their smooth linear part (they are not
differentiable there; the stabilizer never uses it: v_d = 0 inside its ball).
"""

from __future__ import annotations

import math
import operator
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from nh_kinematics.base import chained_field_parts, chained_vector_field, mat, split_last, vec
from nh_kinematics.errors import NhInputError, check_number

from . import _generated_laws

Array = np.ndarray


class LawTerms(NamedTuple):
    """A law and its first derivatives at (t, z)."""

    w: Array  # [..., 2]
    dw_dz: Array  # [..., 2, d]
    dw_dt: Array  # [..., 2]
    rho: Array  # [...]
    drho_dz: Array  # [..., d]


class ChainedLaw(ABC):
    """Feedback ``w(t, z)`` for the chained form with its homogeneous norm."""

    name: str = ""
    chained_dim: int = 3
    dilation: tuple[int, ...] = (1, 1, 2)
    #: gain of the -z2 term; the stabilizer's z2 saturation writes
    #: ``w2 = z2_gain (target - z2)`` and limits the target.
    z2_gain: float = 1.0

    # ------------------------------------------------------------ validation
    def _z(self, z: object) -> Array:
        try:
            za = np.asarray(z, dtype=float)
        except (TypeError, ValueError):
            raise NhInputError(f"{self.name}: z is not numeric: {z!r}") from None
        if za.ndim == 0 or za.shape[-1] != self.chained_dim:
            got = "a scalar" if za.ndim == 0 else f"length {za.shape[-1]}"
            raise NhInputError(
                f"{self.name}: z has {got}, expected {self.chained_dim} chained coordinates"
            )
        if not np.isfinite(za).all():
            raise NhInputError(f"{self.name}: z must be finite, got {za}")
        return za

    def _t(self, t: object) -> Array:
        if type(t) is float and math.isfinite(t):  # fast path for the common scalar time
            return np.float64(t)  # type: ignore[return-value]
        try:
            ta = np.asarray(t, dtype=float)
        except (TypeError, ValueError):
            raise NhInputError(f"{self.name}: t is not numeric: {t!r}") from None
        if not np.isfinite(ta).all():
            raise NhInputError(f"{self.name}: t must be finite, got {ta}")
        return ta

    # ---------------------------------------------------------------- public
    def rho(self, z: object) -> Array:
        """Homogeneous norm of degree one for :attr:`dilation`."""
        return self._rho(self._z(z))

    def rho_gradient(self, z: object) -> Array:
        """``d rho / dz`` [..., d] (0 at z = 0 by convention)."""
        return self._full(np.zeros(()), self._z(z)).drho_dz

    def evaluate(self, t: object, z: object) -> Array:
        """``w(t, z)`` [..., 2]."""
        return self._w(self._t(t), self._z(z))

    def __call__(self, t: object, z: object) -> Array:
        return self.evaluate(t, z)

    def jacobian(self, t: object, z: object) -> tuple[Array, Array]:
        """``(dw/dz [..., 2, d], dw/dt [..., 2])``, analytic."""
        terms = self._full(self._t(t), self._z(z))
        return terms.dw_dz, terms.dw_dt

    def evaluate_full(self, t: object, z: object) -> LawTerms:
        """w, its Jacobians, rho and its gradient in one pass."""
        return self._full(self._t(t), self._z(z))

    def closed_loop(self, t: object, z: object) -> Array:
        """Chained vector field under the law: ``f(t, z) = w1 g1(z) + w2 g2``."""
        za = self._z(z)
        w = self._w(self._t(t), za)
        return chained_vector_field(za, w)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params})"

    @property
    def params(self) -> dict[str, float]:
        return {}

    # ----------------------------------------------------------------- hooks
    @abstractmethod
    def _rho(self, z: Array) -> Array: ...

    @abstractmethod
    def _w(self, t: Array, z: Array) -> Array: ...

    @abstractmethod
    def _full(self, t: Array, z: Array) -> LawTerms: ...

    # By component (the stabilizer's hot path, see nh_kinematics.base.ChainedParts):
    # ``zs`` Python floats for one state, arrays for a batch.  These defaults go
    # through the array hooks; generated laws call their functions directly.
    def _rho_parts(self, zs: Sequence[Any]) -> Any:
        """rho of chained components."""
        return self._rho(np.stack(np.broadcast_arrays(*zs), axis=-1))[()]

    def _full_parts(self, t: Any, zs: Sequence[Any]) -> Sequence[Any]:
        """``(w1, w2, dw1/dz.., dw2/dz.., dw1/dt, dw2/dt, rho, drho/dz..)`` flat."""
        terms = self._full(np.asarray(t, dtype=float), np.stack(np.broadcast_arrays(*zs), -1))
        d = self.chained_dim
        return (*split_last(terms.w), *(terms.dw_dz[..., i, j] for i in range(2)
                                        for j in range(d)),
                *split_last(terms.dw_dt), terms.rho, *split_last(terms.drho_dz))

    def _rate_parts(self, t: Any, zs: Sequence[Any], ms: Sequence[Any]) -> Sequence[Any]:
        """``(w1, w2, dw1/dt, dw2/dt, dw1/dz . f, dw2/dz . f, rho, drho/dz . f)`` with
        ``f = chained field at (z, m)``: the law's rates along a motion whose chained
        input is ``m``.  Generated laws have this contracted in generated code; this
        default contracts :meth:`_full_parts`."""
        f = self._full_parts(t, zs)
        d = self.chained_dim
        field = chained_field_parts(zs, ms)
        return (f[0], f[1], f[2 + 2 * d], f[3 + 2 * d],
                sum(map(operator.mul, f[2 : 2 + d], field)),
                sum(map(operator.mul, f[2 + d : 2 + 2 * d], field)),
                f[4 + 2 * d], sum(map(operator.mul, f[5 + 2 * d :], field)))


def _shape(t: Array, z: Array) -> tuple[int, ...]:
    return np.broadcast_shapes(np.shape(t), z.shape[:-1])


def _numpy_parts(zs: Sequence[Any]) -> list[Any]:
    """Python floats as numpy scalars (the numpy functions rely on numpy's division
    semantics at z = 0, where Python floats would raise ZeroDivisionError)."""
    return [np.float64(z) if type(z) is float else z for z in zs]


def _scalar_terms(d: int, vals: tuple[float, ...]) -> LawTerms:
    """LawTerms of one state from a generated scalar function's flat tuple (views of
    one small array; the regions are disjoint, so in-place edits stay separate)."""
    a = np.array(vals)
    n = 2 * d
    return LawTerms(a[0:2], a[2 : 2 + n].reshape(2, d), a[2 + n : 4 + n], a[4 + n], a[5 + n :])


class _GeneratedLaw(ChainedLaw):
    """A law whose formulas are generated from law_expressions.py (_generated_laws.py).

    ``_gen`` names the law's generated functions; :meth:`_gen_params` is the
    parameter tuple in their argument order.  One state (``z`` of shape [d], scalar
    ``t``, float parameters) takes the ``math`` functions; anything else the numpy
    ones, broadcasting over leading dimensions.
    """

    _gen: str = ""

    def __init_subclass__(cls, **kw: object) -> None:
        super().__init_subclass__(**kw)
        if cls._gen:
            for kind in ("rho", "w", "full", "rate"):
                for path in ("scalar", "numpy"):
                    fn = getattr(_generated_laws, f"{cls._gen}_{kind}_{path}")
                    setattr(cls, f"_g_{kind}_{path}", staticmethod(fn))

    def _gen_params(self) -> tuple[float, ...]:
        return ()

    def _scalar_params(self) -> bool:
        return True

    def _rho_parts(self, zs: Sequence[Any]) -> Any:
        if type(zs[0]) is float:
            return self._g_rho_scalar(*zs)[0]
        return self._g_rho_numpy(*_numpy_parts(zs))[0]

    def _full_parts(self, t: Any, zs: Sequence[Any]) -> Sequence[Any]:
        params = self._gen_params()
        if type(zs[0]) is float and (type(t) is float or np.ndim(t) == 0) and \
                self._scalar_params():
            return self._g_full_scalar(float(t), *zs, *params)
        return self._g_full_numpy(np.asarray(t)[()], *_numpy_parts(zs), *params)

    def _rate_parts(self, t: Any, zs: Sequence[Any], ms: Sequence[Any]) -> Sequence[Any]:
        params = self._gen_params()
        if type(zs[0]) is type(ms[0]) is float and (type(t) is float or np.ndim(t) == 0) \
                and self._scalar_params():
            return self._g_rate_scalar(float(t), *zs, *ms, *params)
        return self._g_rate_numpy(np.asarray(t)[()], *_numpy_parts(zs), *_numpy_parts(ms),
                                  *params)

    def _rho(self, z: Array) -> Array:
        if z.ndim == 1:
            return np.float64(self._rho_parts(z.tolist()))
        return self._rho_parts(split_last(z))

    def _w(self, t: Array, z: Array) -> Array:
        if z.ndim == 1 and np.ndim(t) == 0 and self._scalar_params():
            return np.array(self._g_w_scalar(float(t), *z.tolist(), *self._gen_params()))
        t = t[()]
        return vec(_shape(t, z), self._g_w_numpy(t, *split_last(z), *self._gen_params()))

    def _full(self, t: Array, z: Array) -> LawTerms:
        d = self.chained_dim
        if z.ndim == 1 and np.ndim(t) == 0 and self._scalar_params():
            return _scalar_terms(d, self._full_parts(t, z.tolist()))
        t = t[()]
        v = self._full_parts(t, split_last(z))
        shape = _shape(t, z)
        n = 2 * d
        return LawTerms(
            vec(shape, v[0:2]),
            mat(shape, [v[2 : 2 + d], v[2 + d : 2 + n]]),
            vec(shape, v[2 + n : 4 + n]),
            v[4 + n],
            vec(z.shape[:-1], v[5 + n :]),
        )


class SmoothTimeVarying(_GeneratedLaw):
    """Law (9): smooth, asymptotically (not exponentially) stabilizing."""

    name = "smooth_time_varying"
    chained_dim = 3
    dilation = (1, 1, 2)
    _gen = "smooth_time_varying"


class RhoExponential(_GeneratedLaw):
    """Law (10): rho-exponentially stabilizing, smooth except at z = 0."""

    name = "rho_exponential"
    chained_dim = 3
    dilation = (1, 1, 2)
    _gen = "rho_exponential"


class RhoExponential4(_GeneratedLaw):
    """Four-state rho-exponential law (module docstring); smooth off z = 0 if delta > 0."""

    name = "rho_exponential_4"
    chained_dim = 4
    dilation = (1, 1, 2, 3)
    _gen = "rho_exponential_4"

    def __init__(
        self,
        k1: float = 1.0,
        alpha: float = 4.0,
        k2: float = 6.0,
        k3: float = 11.0,
        k4: float = 6.0,
        delta: float = 0.1,
        omega: float = 1.0,
    ) -> None:
        self.k1 = check_number(f"{self.name}: parameter k1", k1)
        self.alpha = check_number(f"{self.name}: parameter alpha", alpha)
        self.k2 = check_number(f"{self.name}: parameter k2", k2)
        self.k3 = check_number(f"{self.name}: parameter k3", k3)
        self.k4 = check_number(f"{self.name}: parameter k4", k4)
        self.delta = check_number(f"{self.name}: parameter delta", delta, ">= 0")
        self.omega = check_number(f"{self.name}: parameter omega", omega)
        if not self.k2 * self.k3 > self.k4:
            raise NhInputError(
                f"{self.name}: s^3 + k2 s^2 + k3 s + k4 must be Hurwitz (k2 k3 > k4), "
                f"got k2={self.k2}, k3={self.k3}, k4={self.k4}"
            )

    @property
    def params(self) -> dict[str, float]:
        return {
            "k1": self.k1,
            "alpha": self.alpha,
            "k2": self.k2,
            "k3": self.k3,
            "k4": self.k4,
            "delta": self.delta,
            "omega": self.omega,
        }

    def _gen_params(self) -> tuple[float, ...]:
        # read on every call: subclasses (the car law search) set array coefficients
        return (self.k1, self.alpha, self.omega, self.k2, self.k3, self.k4, self.delta)

    def _scalar_params(self) -> bool:
        f = float
        return (type(self.k1) is f and type(self.alpha) is f and type(self.omega) is f
                and type(self.k2) is f and type(self.k3) is f and type(self.k4) is f
                and type(self.delta) is f)


_LAWS: dict[str, type[ChainedLaw]] = {
    "rho_exponential": RhoExponential,
    "smooth_time_varying": SmoothTimeVarying,
    "rho_exponential_4": RhoExponential4,
}
LAW_NAMES: tuple[str, ...] = tuple(_LAWS)


def default_law_name(chained_dim: int) -> str:
    """The rho-exponential law that fits ``chained_dim`` (3 -> (10), 4 -> four-state)."""
    if chained_dim == 3:
        return "rho_exponential"
    if chained_dim == 4:
        return "rho_exponential_4"
    raise NhInputError(f"no law for chained_dim={chained_dim!r}; expected 3 or 4")


def make_law(name: str, **params: float) -> ChainedLaw:
    """Law ``name`` (one of :data:`LAW_NAMES`) with its parameters."""
    try:
        cls = _LAWS[name]
    except (KeyError, TypeError):
        raise NhInputError(
            f"unknown law {name!r}; expected one of {', '.join(LAW_NAMES)}"
        ) from None
    try:
        return cls(**params)
    except TypeError as exc:
        raise NhInputError(f"{name}: bad parameters {sorted(params)}: {exc}") from None


__all__ = [
    "LAW_NAMES",
    "ChainedLaw",
    "LawTerms",
    "RhoExponential",
    "RhoExponential4",
    "SmoothTimeVarying",
    "default_law_name",
    "make_law",
]
