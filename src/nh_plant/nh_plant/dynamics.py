"""The plant: true dynamics of the four systems behind one interface.

``make_plant(name, params=None, effort_limit=None)`` returns a :class:`Plant`
(docs/CORE_API.md, nh_plant part).  ``Plant.step`` advances ``(x, v)`` over
one control period dt by ``substeps`` classical RK4 steps with the efforts T
(clipped to the effort limits) and the disturbance held (zero-order hold).

Inputs may carry leading batch dimensions (``x[..., n]``, ``v[..., r]``,
``T[..., p]``, disturbance ``d[..., q]``, all broadcast together).  A single
state (all 1-D) takes a scalar fast path (Python floats, ``math``); batches
run the same kernel on numpy arrays.  Bad input raises
:class:`~nh_plant.errors.PlantInputError` naming the quantity; a state
outside the model's domain, or a step that would produce one (or a non-finite
value), raises :class:`~nh_plant.errors.PlantSingularStateError`.  NaN is
never integrated or returned.

Deviation from CORE_API.md: the error classes live in ``nh_plant.errors``
(not ``nh_kinematics.errors``) because the plant must not import the
kinematics package; both are ``ValueError`` subclasses.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from nh_kinematics.errors import check_number, is_float_vector, sums_finite
from numpy.typing import ArrayLike

from .car import CarModel
from .errors import PlantInputError, PlantSingularStateError
from .hopping import HoppingModel
from .integrator import rk4_zoh
from .model_base import Array, ReducedModel
from .params import PARAM_TYPES, _Params
from .space_robot import SpaceRobotModel
from .two_wheel import TwoWheelModel

SYSTEM_NAMES: tuple[str, ...] = ("two_wheel", "car", "hopping", "space")
_ALIASES = {"space_robot": "space", "three_wheel": "car", "hopping_robot": "hopping"}
_MODELS: dict[str, type[ReducedModel]] = {
    "two_wheel": TwoWheelModel,
    "car": CarModel,
    "hopping": HoppingModel,
    "space": SpaceRobotModel,
}


def _picker(indices: Sequence[int]) -> Callable[[Sequence[float]], tuple[float, ...]]:
    """``seq -> tuple(seq[i] for i in indices)`` (``itemgetter`` returns a bare item for one
    index and takes no empty list, so those cases are wrapped)."""
    idx = tuple(indices)
    if not idx:
        return lambda seq: ()
    if len(idx) == 1:
        (i,) = idx
        return lambda seq: (seq[i],)
    return operator.itemgetter(*idx)


class Plant:
    """One system's true dynamics with integration, clipping and validation."""

    def __init__(self, model: ReducedModel, effort_limit: ArrayLike | None = None) -> None:
        self.model = model
        self.name = model.name
        self.n, self.r, self.p, self.q = model.n, model.r, model.p, model.q
        self.config_names = model.config_names
        self.velocity_names = model.velocity_names
        self.actuator_names = model.actuator_names
        self.disturbance_names = model.disturbance_names
        self.symmetric = model.symmetric
        self.effort_limit: Array | None = None
        #: the same limits as Python floats (one state clips in floats: cheaper than numpy)
        self.effort_limit_list: list[float] | None = None
        if effort_limit is not None:
            lim = np.broadcast_to(np.asarray(effort_limit, dtype=float), (self.p,)).copy()
            if not np.all(np.isfinite(lim)) or np.any(lim <= 0):
                raise PlantInputError(
                    f"{self.name}: effort_limit={lim.tolist()} must be finite and > 0 "
                    f"for every actuator {self.actuator_names}"
                )
            self.effort_limit = lim
            self.effort_limit_list = lim.tolist()
        #: the read-only all-False mask ``last_clipped`` is when a step clipped nothing
        self.no_clip = np.zeros(self.p, dtype=bool)
        self.no_clip.setflags(write=False)
        #: per-actuator mask [..., p]: which efforts the last ``step`` clipped
        self.last_clipped: np.ndarray = self.no_clip
        #: the efforts [..., p] the last ``step`` applied (after clipping)
        self.last_effort: np.ndarray = np.zeros(self.p)
        na = len(model.active)
        self._na = na
        self._perm = model.config_perm
        self._active = model.active
        self._cyclic = model.cyclic
        # one state: the integrator's layout picked by index in C (no comprehensions)
        self._pick_active = _picker(model.active)
        self._pick_cyclic = _picker(model.cyclic)
        self._pick_config = _picker([j if j < na else j + self.r for j in self._perm])
        self._labels = {
            "x": model.config_names,
            "v": model.velocity_names,
            "T": model.actuator_names,
            "disturbance": model.disturbance_names,
        }

    @property
    def params(self) -> dict[str, float]:
        """The true physical parameters (a copy)."""
        return self.model.params.as_dict()

    # ------------------------------------------------------------------ validation
    def _bad_length(self, qname: str, got: int) -> PlantInputError:
        labels = self._labels[qname]
        return PlantInputError(
            f"{self.name}: {qname} has length {got}, expected {len(labels)} ({', '.join(labels)})"
        )

    def _nonfinite(self, qname: str, values: list[float]) -> PlantInputError | None:
        for label, val in zip(self._labels[qname], values, strict=False):
            if not math.isfinite(val):
                return PlantInputError(f"{self.name}: {qname} component {label} is {val!r}; "
                                       "all components must be finite")
        return None

    def _array(self, qname: str, a: ArrayLike) -> Array:
        size = len(self._labels[qname])
        if is_float_vector(a, size) and sums_finite(a):
            return a  # one well-formed vector (the plant node's per-step path)
        arr = np.asarray(a, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != size:
            raise self._bad_length(qname, 0 if arr.ndim == 0 else arr.shape[-1])
        if not np.all(np.isfinite(arr)):
            bad = ~np.isfinite(arr)
            comp = int(np.argwhere(bad)[0][-1])
            raise PlantInputError(
                f"{self.name}: {qname} component {self._labels[qname][comp]} is non-finite "
                f"({arr[bad].flat[0]!r}); all components must be finite"
            )
        return arr

    def _check_x(self, x: ArrayLike) -> Array:
        arr = self._array("x", x)
        msg = self.model.domain_error(arr)
        if msg is not None:
            raise PlantSingularStateError(msg)
        return arr

    @staticmethod
    def _check_dt(name: str, dt: float, substeps: int) -> tuple[float, int]:
        dt = check_number(f"{name}: dt", dt, error=PlantInputError)
        try:
            k = operator.index(substeps)
        except TypeError:
            raise PlantInputError(f"{name}: substeps={substeps!r} must be an integer") from None
        if k < 1:
            raise PlantInputError(f"{name}: substeps={k} must be >= 1")
        return dt, k

    # ------------------------------------------------------------------ efforts
    def clip_effort(self, T: ArrayLike) -> tuple[Array, np.ndarray]:
        """Clip T[..., p] to the symmetric limits; returns (T_clipped, clipped_mask)."""
        arr = self._array("T", T)
        if self.effort_limit is None:
            return arr, np.zeros(arr.shape, dtype=bool)
        if arr.ndim == 1:  # one vector: in Python floats (np.clip costs ~4 us on a 2-vector)
            pairs = list(zip(arr.tolist(), self.effort_limit_list, strict=True))
            return (np.array([min(max(t, -L), L) for t, L in pairs]),
                    np.array([abs(t) > L for t, L in pairs]))
        lim = self.effort_limit
        return np.clip(arr, -lim, lim), np.abs(arr) > lim

    # ------------------------------------------------------------------ stepping
    def step(
        self,
        x: ArrayLike,
        v: ArrayLike,
        T: ArrayLike,
        dt: float = 0.002,
        substeps: int = 4,
        disturbance: ArrayLike | None = None,
    ) -> tuple[Array, Array]:
        """Advance one control period: RK4 with ``substeps`` steps, T and d held.

        ``disturbance`` is the held disturbance d[..., q] (two-wheel, car: world
        force (d1, d2) on the axle; hopping, space: effort disturbance added to
        T).  Sets :attr:`last_clipped` and :attr:`last_effort` (what was applied).
        Returns ``(x_next, v_next)``.
        """
        xa = np.asarray(x, dtype=float)
        va = np.asarray(v, dtype=float)
        Ta = np.asarray(T, dtype=float)
        da = None if disturbance is None else np.asarray(disturbance, dtype=float)
        if xa.ndim == 1 and va.ndim == 1 and Ta.ndim == 1 and (da is None or da.ndim == 1):
            return self._step_single(xa, va, Ta, da, dt, substeps)
        return self._step_batch(xa, va, Ta, da, dt, substeps)

    def _step_single(
        self, x: Array, v: Array, T: Array, d: Array | None, dt: float, substeps: int
    ) -> tuple[Array, Array]:
        name = self.name
        model = self.model
        if x.shape[0] != self.n:
            raise self._bad_length("x", x.shape[0])
        if v.shape[0] != self.r:
            raise self._bad_length("v", v.shape[0])
        if T.shape[0] != self.p:
            raise self._bad_length("T", T.shape[0])
        if not (dt > 0.0 and dt < math.inf and type(substeps) is int and substeps >= 1):
            dt, substeps = self._check_dt(name, dt, substeps)
        xs = x.tolist()
        vs = v.tolist()
        Ts = T.tolist()
        # one sum is finite iff every term is (barring overflow, then we look closer)
        if not math.isfinite(sum(xs) + sum(vs) + sum(Ts)):
            for qname, vals in (("x", xs), ("v", vs), ("T", Ts)):
                err = self._nonfinite(qname, vals)
                if err is not None:
                    raise err
        ds: list[float] | None = None
        if d is not None:
            if d.shape[0] != self.q:
                raise self._bad_length("disturbance", d.shape[0])
            ds = d.tolist()
            if not math.isfinite(sum(ds)):
                err = self._nonfinite("disturbance", ds)
                if err is not None:
                    raise err
        msg = model.domain_error_scalar(xs)
        if msg is not None:
            raise PlantSingularStateError(msg)
        lim = self.effort_limit_list
        if lim is None:
            self.last_clipped = self.no_clip
        elif any(map(operator.gt, map(abs, Ts), lim)):
            self.last_clipped = np.array([abs(t) > L for t, L in zip(Ts, lim, strict=True)])
            Ts = [min(max(t, -L), L) for t, L in zip(Ts, lim, strict=True)]
        else:
            self.last_clipped = self.no_clip
        self.last_effort = np.array(Ts)
        try:
            out = rk4_zoh(model.rates, [*self._pick_active(xs), *vs], self._pick_cyclic(xs),
                          model.prepare(Ts, ds), dt / substeps, substeps, math)
        except (ZeroDivisionError, OverflowError, ValueError) as exc:
            raise PlantSingularStateError(
                f"{name}: integration step failed ({exc}); the state left the model's domain"
            ) from None
        xn = self._pick_config(out)
        if not math.isfinite(sum(out)):
            raise PlantSingularStateError(
                f"{name}: step produced a non-finite state (dt={dt:g} too large for the motion?)"
            )
        msg = model.domain_error_scalar(xn)
        if msg is not None:
            raise PlantSingularStateError(f"{msg} (reached during the step)")
        na = self._na
        return np.array(xn), np.array(out[na:na + self.r])

    def _step_batch(
        self, x: Array, v: Array, T: Array, d: Array | None, dt: float, substeps: int
    ) -> tuple[Array, Array]:
        name = self.name
        model = self.model
        dt, substeps = self._check_dt(name, dt, substeps)
        x = self._check_x(x)
        v = self._array("v", v)
        T = self._array("T", T)
        shapes = [x.shape[:-1], v.shape[:-1], T.shape[:-1]]
        if d is not None:
            d = self._array("disturbance", d)
            shapes.append(d.shape[:-1])
        try:
            batch = np.broadcast_shapes(*shapes)
        except ValueError:
            raise PlantInputError(
                f"{name}: batch shapes of x, v, T (and disturbance) do not broadcast: {shapes}"
            ) from None
        if self.effort_limit is not None:
            lim = self.effort_limit
            self.last_clipped = np.broadcast_to(np.abs(T) > lim, batch + (self.p,))
            T = np.clip(T, -lim, lim)
        else:
            self.last_clipped = np.zeros(batch + (self.p,), dtype=bool)
        self.last_effort = np.array(T)  # a copy: the caller's array may change later
        # full batch shape for every component: the kernels' in-place operations
        # then never need to broadcast their target (see model_base)
        x = np.broadcast_to(x, batch + (self.n,))
        v = np.broadcast_to(v, batch + (self.r,))
        T = np.broadcast_to(T, batch + (self.p,))
        ys = [x[..., i] for i in self._active] + [v[..., j] for j in range(self.r)]
        yc = [x[..., i] for i in self._cyclic]
        Tc = [T[..., j] for j in range(self.p)]
        dc = None
        if d is not None:
            d = np.broadcast_to(d, batch + (self.q,))
            dc = [d[..., j] for j in range(self.q)]
        with np.errstate(all="ignore"):
            out = rk4_zoh(model.rates, ys, yc, model.prepare(Tc, dc), dt / substeps,
                          substeps, np)
        out = np.broadcast_arrays(*out)
        na = self._na
        xn = np.stack([out[j] if j < na else out[j + self.r] for j in self._perm], axis=-1)
        vn = np.stack(out[na:na + self.r], axis=-1)
        if not (np.all(np.isfinite(xn)) and np.all(np.isfinite(vn))):
            raise PlantSingularStateError(
                f"{name}: step produced a non-finite state (dt={dt:g} too large for the motion?)"
            )
        msg = model.domain_error(xn)
        if msg is not None:
            raise PlantSingularStateError(f"{msg} (reached during the step)")
        return xn, vn

    # ------------------------------------------------------------------ model terms
    def acceleration(
        self, x: ArrayLike, v: ArrayLike, T: ArrayLike, disturbance: ArrayLike | None = None
    ) -> Array:
        """vdot[..., r] = H^-1 (B T + F_d - c) from the integration kernel (T not clipped)."""
        xa = self._check_x(x)
        va = self._array("v", v)
        Ta = self._array("T", T)
        dc = None
        if disturbance is not None:
            da = self._array("disturbance", disturbance)
            dc = [da[..., j] for j in range(self.q)]
        ys = [xa[..., i] for i in self._active] + [va[..., j] for j in range(self.r)]
        k = self.model.rates(ys, self.model.prepare([Ta[..., j] for j in range(self.p)], dc), np)
        na = self._na
        return np.stack(np.broadcast_arrays(*k[na:na + self.r]), axis=-1)

    def reduced_model(self, x: ArrayLike, v: ArrayLike) -> tuple[Array, Array, Array]:
        """(H[..., r, r], c[..., r], G[..., r]) with F = H vdot + c + G, c = D(x)[v v]."""
        xa = self._check_x(x)
        va = self._array("v", v)
        return self.model.reduced_inertia(xa), self.model.coriolis(xa, va), self.model.gravity(xa)

    def coriolis_matrix(self, x: ArrayLike, v: ArrayLike) -> Array:
        """Vcc(x, v)[..., r, r] with Vcc v = c and Hdot = Vcc + Vcc^T (Lemma 1)."""
        return self.model.coriolis_matrix(self._check_x(x), self._array("v", v))

    def actuator_map(self, x: ArrayLike) -> Array:
        """B(x)[..., r, p]: reduced force F = B T."""
        return self.model.actuator_map(self._check_x(x))

    def constraint_map(self, x: ArrayLike) -> Array:
        """R(x)[..., n, r]: xdot = R v (true parameters)."""
        return self.model.constraint_map(self._check_x(x))

    def full_inertia(self, x: ArrayLike) -> Array:
        """H*(x)[..., n, n] of the unreduced model."""
        return self.model.full_inertia(self._check_x(x))

    def kinetic_energy(self, x: ArrayLike, v: ArrayLike) -> Array:
        """1/2 v^T H v = 1/2 xdot^T H* xdot (xdot = R v)."""
        return self.model.kinetic_energy(self._check_x(x), self._array("v", v))

    def momentum(self, x: ArrayLike, v: ArrayLike) -> Array:
        """Conserved momentum (hopping, space); NotImplementedError for the mobile robots."""
        return self.model.momentum(self._check_x(x), self._array("v", v))

    def generalized_force_from_disturbance(self, x: ArrayLike, d: ArrayLike) -> Array:
        """Reduced force F_d[..., r] = E(x) d (two-wheel: R^T (d1, d2, 0))."""
        E = self.model.disturbance_map(self._check_x(x))
        return np.einsum("...ij,...j->...i", E, self._array("disturbance", d))


def make_plant(
    name: str,
    params: _Params | Mapping[str, float] | None = None,
    effort_limit: ArrayLike | None = None,
) -> Plant:
    """Build the plant for ``name`` (``"two_wheel"``, ``"car"``, ``"hopping"``, ``"space"``).

    ``params``: None (paper values), a parameter dataclass of the right type
    (see :mod:`nh_plant.params`), or a mapping of overrides of the defaults.
    ``effort_limit``: None, or a positive scalar / per-actuator array; efforts
    are clipped to [-limit, limit] in :meth:`Plant.step`.
    """
    key = _ALIASES.get(name, name)
    if key not in _MODELS:
        raise PlantInputError(f"unknown system {name!r}; expected one of {SYSTEM_NAMES}")
    ptype = PARAM_TYPES[key]
    p: Any
    if params is None:
        p = ptype()
    elif isinstance(params, ptype):
        p = params
    elif isinstance(params, Mapping):
        try:
            p = ptype(**dict(params))
        except TypeError as exc:
            raise PlantInputError(f"{key}: bad parameters {dict(params)!r} ({exc})") from None
    else:
        raise PlantInputError(
            f"{key}: params must be None, a {ptype.__name__} or a mapping, got {type(params)!r}"
        )
    return Plant(_MODELS[key](p), effort_limit=effort_limit)
