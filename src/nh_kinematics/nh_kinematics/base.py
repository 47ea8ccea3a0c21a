"""Shared interface and validation for the kinematic descriptions.

A :class:`KinematicSystem` is pure kinematic knowledge in the paper's sense:
the constraint map ``xdot = R(x) v`` ((3a)/(6a)), the chained-form chart
``z(x)`` with the input transform ``v = Tm(x) w`` that turns ``xdot = R v``
into the chained system (8)/(22), and the actuator map ``F = B(x) T``.
Nothing here knows an inertia, a mass or a disturbance.

Every public method accepts leading batch dimensions (``x[..., n]``) and
validates its inputs once: wrong trailing length and non-finite values raise
:class:`NhInputError`; states outside the chart raise
:class:`SingularStateError`, with messages that name the system and quantity.
Subclasses implement the underscore hooks on already validated arrays.
"""

from __future__ import annotations

import functools
import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from types import ModuleType
from typing import Any, NamedTuple

import numpy as np

from .errors import NhInputError, SingularStateError, check_number, is_float_vector, sums_finite

Array = np.ndarray


def wrap_angle(a: Array | float) -> Array:
    """Wrap an angle to (-pi, pi]: ``pi - mod(pi - a, 2 pi)``."""
    return math.pi - (math.pi - a) % (2.0 * math.pi)


def chained_field_parts(zs: Sequence[Any], ws: Sequence[Any]) -> list[Any]:
    """Chained form (8)/(22) by component: ``z1' = w1, z2' = w2, z_{k+1}' = z_k w1``."""
    w1, w2 = ws
    return [w1, w2] + [zk * w1 for zk in zs[1:-1]]


def chained_vector_field(z: Array, w: Array) -> Array:
    """Chained form (8)/(22) on arrays ``z[..., d]``, ``w[..., 2]``."""
    shape = np.broadcast_shapes(z.shape[:-1], w.shape[:-1])
    return vec(shape, chained_field_parts(split_last(z), split_last(w)))


class ChartPart(NamedTuple):
    """One inequality of a chart: ``margin > 0`` inside; ``value`` is reported."""

    quantity: str
    value: Array
    margin: Array
    chart: str


class ChainedTerms(NamedTuple):
    """Everything a chained-form controller needs at one (batch of) state(s).

    ``z = z(x)``; ``Tm`` with ``v = Tm w``; ``w = Tm^-1 v`` for the measured v;
    ``Tm_rate = dTm/dx . R(x) v`` (the derivative of Tm along the motion).
    """

    z: Array
    Tm: Array
    w: Array
    Tm_rate: Array


class ChainedParts(NamedTuple):
    """:class:`ChainedTerms` by component, for code written once for both paths.

    One state: Python floats (computed with ``math``); a batch: arrays of the
    batch shape (computed with numpy).  Constant entries may stay floats.
    ``Tm`` and ``Tm_rate`` are ``((a, b), (c, d))`` row by row.
    """

    z: Sequence[Any]
    Tm: tuple[tuple[Any, Any], tuple[Any, Any]]
    w: Sequence[Any]
    Tm_rate: tuple[tuple[Any, Any], tuple[Any, Any]]


def components(a: Array) -> tuple[list[Any], ModuleType]:
    """Components ``a[..., k]`` and the module to compute with: Python floats and ``math``
    for one vector (a tenth of numpy's per-operation cost), arrays and numpy for a batch."""
    if a.ndim == 1:
        return a.tolist(), math
    return [a[..., k] for k in range(a.shape[-1])], np


def stack_parts(entries: Sequence[Any]) -> Array:
    """``[..., k]`` array from components (floats, or arrays broadcasting together)."""
    if all(type(e) is float for e in entries):
        return np.array(entries)
    return vec(np.broadcast_shapes(*(np.shape(e) for e in entries)), entries)


class KinematicSystem(ABC):
    """Kinematic description of one nonholonomic system (see module docstring)."""

    name: str = ""
    config_names: tuple[str, ...] = ()
    velocity_names: tuple[str, ...] = ()
    actuator_names: tuple[str, ...] = ()
    chained_dim: int = 3
    #: True for systems whose constraint is a conserved momentum (symmetry).
    symmetric: bool = False
    #: Coordinates that are headings on the circle (wrapped when offsets are taken).
    heading_coordinates: tuple[int, ...] = ()

    def __init__(self, goal: Sequence[float] | Array | None) -> None:
        g = self.default_goal() if goal is None else goal
        g = self._vector(g, self.n, "goal", self.config_names)
        if g.ndim != 1:
            raise NhInputError(f"{self.name}: goal must be a single configuration, got {g.shape}")
        self._validate_goal(g)
        g = g.copy()
        g.flags.writeable = False
        self.goal: Array = g
        #: the goal as Python floats (the one-state path computes with ``math``)
        self._goal: tuple[float, ...] = tuple(g.tolist())

    # ------------------------------------------------------------------ sizes
    @property
    def n(self) -> int:
        """Number of configuration coordinates."""
        return len(self.config_names)

    @property
    def r(self) -> int:
        """Number of reduced velocities (independent motions)."""
        return len(self.velocity_names)

    @property
    def p(self) -> int:
        """Number of actuators."""
        return len(self.actuator_names)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(goal={self.goal.tolist()}, params={self.params})"

    def goal_offset(self, x: Array) -> Array:
        """``x - goal`` per coordinate ``[..., n]``, headings wrapped to (-pi, pi]."""
        d = np.asarray(x, dtype=float) - self.goal
        for i in self.heading_coordinates:
            d[..., i] = wrap_angle(d[..., i])
        return d

    @property
    def params(self) -> dict[str, float]:
        """Kinematic parameters (the only numbers besides the goal)."""
        return {}

    # ------------------------------------------------------------- validation
    def _vector(self, a: object, size: int, quantity: str, names: Sequence[str]) -> Array:
        """Float array with trailing length ``size`` and only finite entries."""
        if is_float_vector(a, size) and sums_finite(a):  # the hot path: one good vector
            return a
        try:
            arr = np.asarray(a, dtype=float)
        except (TypeError, ValueError):
            raise NhInputError(f"{self.name}: {quantity} is not numeric: {a!r}") from None
        if arr.ndim == 0 or arr.shape[-1] != size:
            got = "a scalar" if arr.ndim == 0 else f"length {arr.shape[-1]}"
            raise NhInputError(
                f"{self.name}: {quantity} has {got}, expected {size} ({', '.join(names)})"
            )
        finite = all(map(math.isfinite, arr.tolist())) if arr.ndim == 1 else np.isfinite(arr).all()
        if not finite:
            bad = np.argwhere(~np.isfinite(arr))[0]
            comp = names[int(bad[-1])]
            where = "" if arr.ndim == 1 else f" at batch index {tuple(int(i) for i in bad[:-1])}"
            raise NhInputError(
                f"{self.name}: {quantity} must be finite, got {comp}={arr[tuple(bad)]}{where}"
            )
        return arr

    def _state(self, x: object) -> Array:
        return self._vector(x, self.n, "x", self.config_names)

    def _velocity(self, v: object, quantity: str = "v") -> Array:
        return self._vector(v, self.r, quantity, self.velocity_names)

    def _validate_goal(self, goal: Array) -> None:
        """Reject goals outside the chart (subclasses add their own rules, and may first
        derive from the goal what their ``_chart_values`` needs: the space robot's th2
        interval)."""
        for part in self._chart_parts(goal.tolist()):
            if not part.margin > 0.0:
                raise NhInputError(f"{self.name}: goal {part.quantity}={float(part.value):.8g}"
                                   f" is outside the chart {part.chart}")

    # ------------------------------------------------------------------ chart
    def _chart_values(self, xs: Sequence[Any]) -> tuple[tuple[Any, Any], ...]:
        """``(value, margin)`` of each chart inequality (margin > 0 inside) at the
        components ``xs`` of a validated state (floats for one state, arrays for a
        batch), in the order of :meth:`_chart_names`; none: the chart is everywhere."""
        return ()

    def _chart_names(self) -> tuple[tuple[str, str], ...]:
        """``(quantity, chart)`` of each inequality: the errors' words, apart from the
        values so that the per-state check builds no records."""
        return ()

    def _chart_parts(self, xs: Sequence[Any]) -> tuple[ChartPart, ...]:
        """The chart's inequalities at ``xs`` as :class:`ChartPart` records."""
        return tuple(ChartPart(q, v, m, c) for (q, c), (v, m)
                     in zip(self._chart_names(), self._chart_values(xs), strict=True))

    def _require_chart(self, x: Array, margin: float = 0.0, only: str | None = None) -> None:
        """Raise SingularStateError unless every chart margin exceeds ``margin``."""
        for part in self._chart_parts(x.tolist() if x.ndim == 1 else split_last(x)):
            if only is not None and part.quantity != only:
                continue
            if x.ndim == 1 and part.margin > margin:  # one state: no array round trip
                continue
            ok = np.asarray(part.margin > margin)
            if ok.all():
                continue
            bad = tuple(int(i) for i in np.argwhere(~np.asarray(ok))[0]) if x.ndim > 1 else ()
            value = float(np.asarray(part.value)[bad])
            where = (f" at batch index {bad} ({int(np.count_nonzero(~ok))} states)"
                     if x.ndim > 1 else "")
            raise SingularStateError(f"{self.name}: {part.quantity}={value:.8g} is outside "
                                     f"the chart {part.chart} (margin {margin:g}){where}")

    def chart_margin(self, x: object) -> Array:
        """Distance to the singular set (> 0 inside the chart; inf if there is none)."""
        xa = self._state(x)
        margins = [m for _, m in self._chart_values(
            xa.tolist() if xa.ndim == 1 else split_last(xa))]
        m = functools.reduce(np.minimum, margins, np.full(xa.shape[:-1], np.inf))
        return np.asarray(m, dtype=float)

    def check_state(self, x: object, margin: float = 1e-3) -> None:
        """Raise unless ``x`` is well formed and at least ``margin`` inside the chart."""
        margin = check_number(f"{self.name}: margin", margin, ">= 0")
        self._require_chart(self._state(x), margin)

    def chained_z2_interval(self, margin: float = 0.0) -> tuple[float, float]:
        """Range of z2 over the chart shrunk by ``margin`` (``(-inf, inf)`` if unbounded).

        The stabilizer must keep z2 inside it: z2 outside the range has no state.
        """
        return (-math.inf, math.inf)

    # ------------------------------------------------------------- kinematics
    def constraint_map(self, x: object) -> Array:
        """R(x)[..., n, r] with ``xdot = R(x) v``."""
        xa = self._state(x)
        self._check_R_domain(xa)
        return self._R(xa)

    def configuration_rate(self, x: object, v: object) -> Array:
        """``xdot = R(x) v`` [..., n] (one state in floats: the plant node's per-step path)."""
        xa, va = self._state(x), self._velocity(v)
        self._check_R_domain(xa)
        if xa.ndim == 1 and va.ndim == 1:
            v1, v2 = va.tolist()
            return np.array([a * v1 + b * v2 for a, b in self._R_entries(xa.tolist(), math)])
        return (self._R(xa) @ va[..., None])[..., 0]

    def joint_rates(self, x: object, v: object) -> Array:
        """``B(x)^T v`` [..., p]: the actuated joints' rates (power ``F . v = T . B^T v``)."""
        xa, va = self._state(x), self._velocity(v)
        if xa.ndim == 1 and va.ndim == 1:
            v1, v2 = va.tolist()
            (a, b), (c, d) = self._B_entries(xa.tolist(), math)
            return np.array([a * v1 + c * v2, b * v1 + d * v2])
        return (np.swapaxes(self._B(xa), -1, -2) @ va[..., None])[..., 0]

    def constraint_matrix(self, x: object) -> Array | None:
        """A(x)[..., m, n] with ``A xdot = 0`` (explicit constraints); None if symmetric."""
        self._state(x)
        return None

    def momentum_constraint(self, x: object) -> Array | None:
        """Conserved-momentum rows (zero-momentum constraint); None for mobile robots."""
        self._state(x)
        return None

    def chained_coordinates(self, x: object) -> Array:
        """Chained-form coordinates z(x)[..., chained_dim], zero at the goal."""
        xa = self._state(x)
        self._require_chart(xa)
        return self._z(xa)

    def _z(self, x: Array) -> Array:
        xs, xp = components(x)
        return vec(x.shape[:-1], self._z_parts(xs, xp))

    def chained_input_matrix(self, x: object) -> Array:
        """Tm(x)[..., r, r] with ``v = Tm w``."""
        xa = self._state(x)
        self._require_chart(xa)
        return self._Tm(xa)

    def chained_input_matrix_rate(self, x: object, xdot: object) -> Array:
        """Directional derivative ``dTm/dx . xdot`` (analytic), [..., r, r]."""
        xa = self._state(x)
        xd = self._vector(xdot, self.n, "xdot", self.config_names)
        self._require_chart(xa)
        return self._Tm_rate(xa, xd)

    def velocity_from_chained(self, x: object, w: object) -> Array:
        """``v = Tm(x) w``."""
        xa = self._state(x)
        wa = self._vector(w, self.r, "w", ("w1", "w2"))
        self._require_chart(xa)
        return (self._Tm(xa) @ wa[..., None])[..., 0]

    def chained_from_velocity(self, x: object, v: object) -> Array:
        """``w = Tm(x)^-1 v`` (closed-form inverse)."""
        xa = self._state(x)
        va = self._velocity(v)
        self._require_chart(xa)
        return (self._Tm_inv(xa) @ va[..., None])[..., 0]

    def chained_terms(self, x: object, v: object, margin: float = 0.0) -> ChainedTerms:
        """z, Tm, w = Tm^-1 v and dTm/dt along ``xdot = R(x) v``, in one validated call.

        Raises SingularStateError unless x is more than ``margin`` inside the chart.
        """
        xa = self._state(x)
        va = self._velocity(v)
        p = self.chained_parts(xa, va, margin)
        xshape = xa.shape[:-1]
        shape = np.broadcast_shapes(xshape, va.shape[:-1])
        return ChainedTerms(vec(xshape, p.z), mat(xshape, p.Tm), vec(shape, p.w),
                            mat(shape, p.Tm_rate))

    def chained_parts(self, x: object, v: object, margin: float = 0.0) -> ChainedParts:
        """:meth:`chained_terms` by component (:class:`ChainedParts`): floats or arrays."""
        xa, va = x, v
        if not (is_float_vector(x, self.n) and is_float_vector(v, self.r)):
            xa, va = self._state(x), self._velocity(v)  # converts, or says what is wrong
        if xa.ndim == 1 and va.ndim == 1:  # one state: checked on the lists it computes with
            xs, vs = xa.tolist(), va.tolist()
            good = math.isfinite(sum(xs) + sum(vs))
            for _, chart_margin in self._chart_values(xs) if good else ():
                if not chart_margin > margin:
                    good = False
                    break
            if not good:  # raise what is wrong (finite terms whose sum overflows: go on)
                self._state(xa)
                self._velocity(va)
                self._require_chart(xa, margin)
            try:
                return self._chained_parts(xs, vs, math)
            except (ZeroDivisionError, OverflowError):
                pass  # at the chart's edge (sin th2 ~ 1e-300): numpy's inf, as a batch
        else:
            self._require_chart(xa, margin)
        return self._chained_parts(split_last(xa), split_last(va), np)

    # -------------------------------------------------------------- actuators
    def generalized_force_map(self, x: object) -> Array:
        """M(x)[..., n, p]: generalized forces on the coordinates x from efforts T."""
        return self._M(self._state(x))

    def actuator_map(self, x: object) -> Array:
        """B(x)[..., r, p] with reduced force ``F = B T`` (``B = R^T M``)."""
        return self._B(self._state(x))

    def efforts_from_force(self, x: object, F: object) -> Array:
        """Efforts T with ``B(x) T = F`` (exact inverse: here p = r and B is invertible)."""
        xa = self._state(x)
        Fa = self._vector(F, self.r, "F", self.velocity_names)
        if xa.ndim == 1 and Fa.ndim == 1:  # one state (the tracker's per-sample path)
            F1, F2 = Fa.tolist()
            (a, b), (c, d) = self._B_inv_entries(xa.tolist(), math)
            return np.array([a * F1 + b * F2, c * F1 + d * F2])
        return (self._B_inv(xa) @ Fa[..., None])[..., 0]

    # ------------------------------------------------------------------ hooks
    @classmethod
    @abstractmethod
    def default_goal(cls) -> Array:
        """The paper's goal configuration."""

    def _check_R_domain(self, x: Array) -> None:
        """Raise if R(x) is undefined at a validated state (default: defined everywhere)."""
        return None

    @abstractmethod
    def _R_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, ...], ...]:
        """Rows of R(x) by component (see :class:`ChainedParts` for ``xs``, ``xp``)."""

    def _R(self, x: Array) -> Array:
        return assemble(self._R_entries, x)

    @abstractmethod
    def _z_parts(self, xs: Sequence[Any], xp: ModuleType) -> list[Any]:
        """z(x) by component (see :class:`ChainedParts`)."""

    @abstractmethod
    def _chained_parts(self, xs: Sequence[Any], vs: Sequence[Any], xp: ModuleType
                       ) -> ChainedParts:
        """z, Tm, w = Tm^-1 v and dTm/dt along ``xdot = R v`` by component."""

    @abstractmethod
    def _Tm(self, x: Array) -> Array: ...

    @abstractmethod
    def _Tm_inv(self, x: Array) -> Array: ...

    @abstractmethod
    def _Tm_rate(self, x: Array, xdot: Array) -> Array: ...

    @abstractmethod
    def _M(self, x: Array) -> Array: ...

    @abstractmethod
    def _B_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, ...], ...]:
        """Rows of B(x) = R^T M (r x p) by component."""

    def _B(self, x: Array) -> Array:
        return assemble(self._B_entries, x)

    @abstractmethod
    def _B_inv_entries(self, xs: Sequence[Any], xp: ModuleType) -> tuple[tuple[Any, ...], ...]:
        """Rows of B(x)^-1 by component."""

    def _B_inv(self, x: Array) -> Array:
        return assemble(self._B_inv_entries, x)


def split_last(a: Array) -> tuple[Array, ...]:
    """Components ``a[..., k]``; numpy scalars for a single vector (cheap arithmetic)."""
    if a.ndim == 1:
        return tuple(a)
    return tuple(a[..., k] for k in range(a.shape[-1]))


def vec(shape: tuple[int, ...], entries: Sequence[Array | float]) -> Array:
    """Stack entries (scalars or arrays broadcasting to ``shape``) into ``[*shape, k]``."""
    if not shape:
        return np.array(entries, dtype=float)
    out = np.empty(shape + (len(entries),))
    for k, e in enumerate(entries):
        out[..., k] = e
    return out


def mat(shape: tuple[int, ...], rows: Sequence[Sequence[Array | float]]) -> Array:
    """Assemble a ``[*shape, rows, cols]`` matrix batch from entry-wise expressions."""
    if not shape:
        return np.array(rows, dtype=float)
    out = np.empty(shape + (len(rows), len(rows[0])))
    for i, row in enumerate(rows):
        for j, e in enumerate(row):
            out[..., i, j] = e
    return out


def assemble(entries: Any, x: Array) -> Array:
    """The matrix ``[..., rows, cols]`` whose rows ``entries(xs, xp)`` gives by component."""
    xs, xp = components(x)
    return mat(x.shape[:-1], entries(xs, xp))


def goal_frame(goal: Sequence[float]) -> tuple[float, float, float, float, float]:
    """``(xg, yg, thg, cos thg, sin thg)`` of a planar goal, for :func:`planar_goal_frame`
    (computed once per system, not per state)."""
    return (goal[0], goal[1], goal[2], math.cos(goal[2]), math.sin(goal[2]))


def planar_goal_frame(xs: Sequence[Any], frame: Sequence[float]) -> tuple[Any, Any, Any]:
    """Position and heading in the goal frame: rotate ``(x - xg, y - yg)`` by ``-thg``.

    ``xs``: the state's components; ``frame``: :func:`goal_frame` of the goal.  Returns
    ``(xl, yl, thl)`` with ``thl = wrap(th - thg)`` in (-pi, pi].  The kinematics of
    both mobile robots are invariant under this rigid motion.
    """
    xg, yg, thg, cg, sg = frame
    dx = xs[0] - xg
    dy = xs[1] - yg
    return cg * dx + sg * dy, -sg * dx + cg * dy, wrap_angle(xs[2] - thg)


__all__ = [
    "ChainedParts",
    "ChainedTerms",
    "ChartPart",
    "KinematicSystem",
    "chained_field_parts",
    "assemble",
    "chained_vector_field",
    "components",
    "goal_frame",
    "split_last",
    "stack_parts",
    "vec",
    "mat",
    "planar_goal_frame",
    "wrap_angle",
]
