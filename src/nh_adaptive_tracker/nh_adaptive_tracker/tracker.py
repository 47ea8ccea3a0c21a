"""Velocity trackers for the reduced dynamics F = H(x) vdot + D(x)[v v] + G(x).

The paper's tracker is law (12) (Colbaugh, Barany, Glass):

    e  = v_d - v
    F  = A vdot_d + B [v v_d] + f + k e
    f' = -sigma f + beta e
    A' = -sigma A + beta e vdot_d^T
    B' = -sigma B + beta e [v v_d]^T

with f, A, B zero at start and ``[a b]`` the Kronecker product. It uses no
model of H, D or G: this module must never import the plant.

Written once, as the linear-in-parameters form adaptive control writes it:
the adaptive elements side by side are one parameter matrix
``Theta = [f A B]`` (r x m, m = 1 + r + r^2), the regressor is
``y = (1, vdot_d, [v v_d])``, and law (12) is

    F = Theta y + k e,        Theta' = -sigma Theta + beta e y^T.

The same operations serve a batch of starts (``v[B, r]``, the experiments: numpy
over ``Theta [r, m, B]``), with gains that may differ per start
(:meth:`AdaptiveTracker.per_start`) and a per-start freeze, and one state
(``v[r]``, the tracker node's hot path: the same operations written out per
element on floats, generated per r by :func:`unrolled_update_source`).

Discretisation (the paper integrates "by the trapezoidal rule at 2 ms"): each
adaptive element obeys the linear ODE ``p' = -sigma p + beta u(t)``; the
trapezoidal (Tustin) rule for it, with u sampled at t_{k-1} and t_k, is

    p_k = ((1 - sigma dt/2) p_{k-1} + beta dt/2 (u_{k-1} + u_k)) / (1 + sigma dt/2)

so the force at sample k already uses the error measured at sample k. The
leak term is integrated implicitly by the same rule (no extra stability limit).

Also here, for comparison only (ablations a user will want):

- ``ProportionalTracker``: F = k e (no adaptation, no feed-forward).
- ``ComputedTorqueTracker``: F = H vdot_d + D[v v] + G + k e with a model that
  is *handed in* (possibly wrong). It knows nothing about where the model
  comes from; the experiment harness passes the plant's (or a perturbed) model.

All trackers accept a leading batch dimension (``v[B, r]``) and take the
configuration ``x`` as a keyword (only the computed-torque baseline uses it).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from nh_kinematics.errors import (
    NhInputError,
    check_number,
    check_numbers,
    is_float_vector,
    sums_finite,
)

TRACKER_LAWS = ("adaptive", "proportional", "computed_torque")
Array = np.ndarray


@dataclass(frozen=True)
class TrackerGains:
    """Gains of law (12). Defaults are the paper's, used unchanged for all systems."""

    k: float = 10.0
    sigma: float = 0.1
    beta: float = 10.0

    def __post_init__(self) -> None:
        for name in ("k", "sigma", "beta"):
            check_number(f"tracker gain {name}", getattr(self, name))


def kron_velocity(v: Array, v_d: Array) -> Array:
    """The paper's ``[v v_d]``: (v1 vd1, v1 vd2, ..., vr vdr), batched."""
    return (v[..., :, None] * v_d[..., None, :]).reshape(*v.shape[:-1], v.shape[-1] ** 2)


def regressor(v: Array, v_d: Array, vdot_d: Array) -> Array:
    """``y = (1, vdot_d, [v v_d])`` of law (12), shape ``[1 + r + r^2, ...]`` (batch last)."""
    r, rest = v.shape[0], v.shape[1:]
    y = np.empty((1 + r + r * r, *rest))
    y[0] = 1.0
    y[1:1 + r] = vdot_d
    y[1 + r:] = (v[:, None] * v_d[None, :]).reshape(r * r, *rest)
    return y


# One state: generated straight-line code. Measured reason (this VM, r = 2, three
# interleaved pairs): law (12) on numpy [r, m] arrays, a dozen numpy calls on 2- and
# 14-element arrays, cost 14.8-17.1 us per sample on a slow day (8.7 on a quiet one);
# the same operations on floats, unrolled, 4.7-6.3 (README Performance). Generated per
# r, once per process.


def unrolled_update_source(r: int) -> str:
    """Python source of one state's law (12) step for reduced dimension ``r``: the batch
    path's operations (:func:`regressor`, the integrand ``e y^T``, the Tustin step,
    ``F = Theta y + k e``) per element on floats, Theta and the integrand memory as
    flat row-major ``[r, m]`` lists. ``hold``: keep Theta (frozen, or no previous
    sample). Returns ``(F, Theta, integrand)``."""
    m = 1 + r + r * r
    idx = [(i, j) for i in range(r) for j in range(m)]

    def names(prefix: str, count: int) -> str:
        return ", ".join(f"{prefix}{n}" for n in range(count)) + ","

    lines = [
        "def update_one_state(v, vd, ad, theta, prev, decay, gain, k, hold):",
        f"    {names('v', r)} = v",
        f"    {names('d', r)} = vd",
        f"    {names('a', r)} = ad",
        *(f"    e{i} = d{i} - v{i}" for i in range(r)),
        "    y0 = 1.0",
        *(f"    y{1 + i} = a{i}" for i in range(r)),
        *(f"    y{1 + r + i * r + j} = v{i} * d{j}" for i in range(r) for j in range(r)),
        *(f"    u{n} = e{i} * y{j}" for n, (i, j) in enumerate(idx)),
        "    if not hold:",
        f"        {names('t', r * m)} = theta",
        f"        {names('p', r * m)} = prev",
        "        theta = [" + ", ".join(f"t{n} * decay + (p{n} + u{n}) * gain"
                                       for n in range(r * m)) + "]",
        f"    {names('t', r * m)} = theta",
        "    F = [" + ", ".join(
            " + ".join(f"t{i * m + j} * y{j}" for j in range(m)) + f" + k * e{i}"
            for i in range(r)) + "]",
        f"    return F, theta, [{names('u', r * m)}]",
    ]
    return "\n".join(lines) + "\n"


@functools.cache
def _unrolled_update(r: int) -> Callable[..., tuple[list[float], list[float], list[float]]]:
    namespace: dict[str, Any] = {}
    exec(compile(unrolled_update_source(r), f"<law (12) one state r={r}>", "exec"),  # noqa: S102
         namespace)
    return namespace["update_one_state"]


def _batch_last(a: Array) -> Array:
    """``[B, r]`` -> contiguous ``[r, B]`` (one state ``[r]`` as is)."""
    return a if a.ndim == 1 else np.ascontiguousarray(a.T)


def _check_shape(name: str, value: Array, shape: tuple[int, ...]) -> Array:
    arr = np.asarray(value, dtype=float)
    if arr.shape != shape:
        raise NhInputError(f"tracker: {name} has shape {arr.shape}, expected {shape}")
    return arr


def _check_finite(**named: Array) -> None:
    for name, arr in named.items():
        if not np.all(np.isfinite(arr)):
            raise NhInputError(f"tracker: {name} contains non-finite values: {arr}")


def _check_vector(name: str, value: Array, shape: tuple[int, ...]) -> Array:
    arr = _check_shape(name, value, shape)
    _check_finite(**{name: arr})
    return arr


def _check_r(r: int) -> int:
    if not (isinstance(r, int) and r >= 1):
        raise NhInputError(f"tracker: reduced dimension r={r!r} must be a positive int")
    return r


class AdaptiveTracker:
    """Law (12), model-free, generic in the reduced dimension r (module docstring).

    ``update`` is called once per sample with the measured v and the desired
    v_d, vdot_d of that sample; it advances Theta by one trapezoidal step
    (none at the first sample, where it is zero) and returns F.
    """

    law = "adaptive"

    def __init__(
        self,
        r: int,
        gains: TrackerGains | None = None,
        dt: float = 0.002,
        batch_shape: tuple[int, ...] = (),
    ) -> None:
        g = gains or TrackerGains()
        self.gains = g
        self._setup(r, dt, batch_shape, g.k, g.sigma, g.beta)

    @classmethod
    def per_start(cls, r: int, k: float | Array, sigma: float | Array, beta: float | Array,
                  dt: float, batch: int) -> AdaptiveTracker:
        """A batch of ``batch`` starts whose gains may differ (each a number or ``[batch]``).

        ``beta = 0`` is allowed here: Theta then stays zero and F = k e (the
        proportional law), the end point of a sweep over beta.
        """
        self = cls.__new__(cls)
        self.gains = None  # per start: see k, sigma, beta
        self._setup(r, dt, (int(batch),), check_numbers("per-start k", k, batch),
                    check_numbers("per-start sigma", sigma, batch),
                    check_numbers("per-start beta", beta, batch, ">= 0"))
        return self

    def _setup(self, r: int, dt: float, batch_shape: tuple[int, ...],
               k: float | Array, sigma: float | Array, beta: float | Array) -> None:
        self.r = _check_r(r)
        self.dt = check_number("tracker: sample period dt", dt)
        self.batch_shape = tuple(batch_shape)
        self.m = 1 + r + r * r
        self.k, self.sigma, self.beta = k, sigma, beta
        # Tustin coefficients of p' = -sigma p + beta u.  Inside, the batch axis
        # is last (Theta [r, m, B], e [r, B]): per-start coefficients [B]
        # broadcast along it and every numpy operation runs on contiguous rows.
        hs = 0.5 * np.asarray(sigma, dtype=float) * self.dt
        self._decay = (1.0 - hs) / (1.0 + hs)
        self._gain = 0.5 * np.asarray(beta, dtype=float) * self.dt / (1.0 + hs)
        self._k = np.asarray(k, dtype=float)
        if not np.ndim(self._decay):
            self._decay, self._gain, self._k = float(self._decay), float(self._gain), float(k)
        self._shape = (*self.batch_shape, r)
        self._one_state = None if self.batch_shape else _unrolled_update(r)
        self.reset()

    def reset(self, starts: Array | None = None) -> None:
        """Zero Theta and the integrand memory (of every start, or of the masked ones)."""
        if self._one_state is not None:  # one state: flat [r, m] lists
            if starts is None or np.any(starts):
                self._theta: Any = [0.0] * (self.r * self.m)
                self._prev: Any = None
            return
        if starts is None:
            self._theta = np.zeros((self.r, self.m, *self.batch_shape))
            # integrand u = e y^T of the previous sample (None: no previous sample)
            self._prev = None
            return
        m = np.asarray(starts, dtype=bool)
        self._theta[..., m] = 0.0
        if self._prev is not None:
            self._prev[..., m] = 0.0

    def update(self, v: Array, v_d: Array, vdot_d: Array,
               freeze: bool | Array = False, x: Array | None = None) -> Array:
        """Advance the adaptation one sample and return the reduced force F.

        ``freeze`` (a bool, or a mask of the batch's starts) holds Theta
        (anti-windup while the actuators saturate); the integrand memory still
        moves on so the next step integrates only from this sample.
        """
        if self._one_state is not None:
            return self._update_one_state(v, v_d, vdot_d, bool(freeze))
        shape = self._shape
        v = _batch_last(_check_shape("v", v, shape))
        v_d = _batch_last(_check_shape("v_d", v_d, shape))
        vdot_d = _batch_last(_check_shape("vdot_d", vdot_d, shape))
        if not sums_finite(v, v_d, vdot_d):  # then look closer (overflow, or which one)
            _check_finite(v=v, v_d=v_d, vdot_d=vdot_d)
        e = v_d - v
        y = regressor(v, v_d, vdot_d)
        u = e[:, None] * y[None, :]  # the integrand e y^T
        prev, theta = self._prev, self._theta
        if prev is not None:
            mask = None if type(freeze) is bool else np.asarray(freeze, dtype=bool)
            if not (freeze if mask is None else mask.any()):  # nothing held
                theta *= self._decay
                prev += u
                prev *= self._gain
                theta += prev
            elif mask is not None and mask.ndim:  # some starts of a batch hold theirs
                moved = self._decay * theta + self._gain * (prev + u)
                self._theta = theta = np.where(mask, theta, moved)
        self._prev = u
        # Theta y (one state: a matrix-vector product, 2x cheaper than einsum there)
        F = theta @ y if y.ndim == 1 else np.einsum("ijb,jb->ib", theta, y)
        F += self._k * e
        return F.T

    def _update_one_state(self, v: Array, v_d: Array, vdot_d: Array, freeze: bool) -> Array:
        """:meth:`update` for one state (the generated code, module docstring)."""
        r = self.r
        inputs = []
        for name, value in (("v", v), ("v_d", v_d), ("vdot_d", vdot_d)):
            if not is_float_vector(value, r):  # anything else: the explaining checks
                value = _check_shape(name, value, (r,))
            inputs.append(value.tolist())
        vl, vdl, adl = inputs
        if not math.isfinite(sum(vl) + sum(vdl) + sum(adl)):  # then look closer
            _check_finite(v=np.array(vl), v_d=np.array(vdl), vdot_d=np.array(adl))
        prev = self._prev
        F, self._theta, self._prev = self._one_state(
            vl, vdl, adl, self._theta, prev, self._decay, self._gain, self._k,
            prev is None or freeze)
        return np.array(F)

    @property
    def theta(self) -> Array:
        """Theta = [f A B] (``[r, m]``, or ``[B, r, m]`` for a batch; a copy)."""
        if self._one_state is not None:
            return np.array(self._theta).reshape(self.r, self.m)
        return np.moveaxis(self._theta, (0, 1), (-2, -1)).copy()

    # the paper's names for the blocks of Theta
    @property
    def f(self) -> Array:
        return self.theta[..., :, 0]

    @property
    def A(self) -> Array:
        return self.theta[..., :, 1:1 + self.r]

    @property
    def B(self) -> Array:
        return self.theta[..., :, 1 + self.r:]

    def norms(self) -> tuple[float, float, float] | tuple[Array, Array, Array]:
        """(|f|, |A|_F, |B|_F): floats for one state, arrays ``[B]`` for a batch."""
        r = self.r
        if self._one_state is not None:  # one state: Python floats (per-message path)
            m, th = self.m, self._theta
            rows = [th[i * m:(i + 1) * m] for i in range(r)]
            return (math.sqrt(sum(row[0] * row[0] for row in rows)),
                    math.sqrt(sum(a * a for row in rows for a in row[1:1 + r])),
                    math.sqrt(sum(b * b for row in rows for b in row[1 + r:])))
        sq = self._theta * self._theta
        return (np.sqrt(sq[:, 0].sum(axis=0)), np.sqrt(sq[:, 1:1 + r].sum(axis=(0, 1))),
                np.sqrt(sq[:, 1 + r:].sum(axis=(0, 1))))


class _StatelessTracker:
    """What the non-adaptive trackers share: checked r, gains and dt; nothing to
    reset and no adaptive parameters (norms are zero)."""

    def __init__(self, r: int, gains: TrackerGains | None = None, dt: float = 0.002,
                 batch_shape: tuple[int, ...] = ()) -> None:
        self.r = _check_r(r)
        self.gains = gains or TrackerGains()
        self.dt = check_number("tracker: sample period dt", dt)
        self._shape = (*tuple(batch_shape), r)

    def reset(self, starts: Array | None = None) -> None:
        """Nothing to reset (stateless)."""

    def norms(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)


class ProportionalTracker(_StatelessTracker):
    """Ablation: F = k e, no adaptation and no feed-forward."""

    law = "proportional"

    def update(self, v: Array, v_d: Array, vdot_d: Array,
               freeze: bool | Array = False, x: Array | None = None) -> Array:
        v = _check_vector("v", v, self._shape)
        v_d = _check_vector("v_d", v_d, self._shape)
        return self.gains.k * (v_d - v)


class ReducedModel(Protocol):
    """What a computed-torque tracker is handed: F = H vdot + c + G at (x, v)."""

    def reduced_model(
        self, x: Array, v: Array
    ) -> tuple[Array, Array, Array]: ...


class ComputedTorqueTracker(_StatelessTracker):
    """Baseline with a given (possibly wrong) model, for comparison only.

    F = H vdot_d + c(x, v) + G + k e, i.e. exact feed-forward plus the same
    velocity feedback as law (12). The only tracker that needs the
    configuration: ``update(..., x=x)``.
    """

    law = "computed_torque"

    def __init__(self, r: int, model: ReducedModel, gains: TrackerGains | None = None,
                 dt: float = 0.002, batch_shape: tuple[int, ...] = ()) -> None:
        super().__init__(r, gains, dt, batch_shape)
        self.model = model

    def update(self, v: Array, v_d: Array, vdot_d: Array,
               freeze: bool | Array = False, x: Array | None = None) -> Array:
        if x is None:
            raise NhInputError("computed-torque tracker: update needs the configuration x")
        v = _check_vector("v", v, self._shape)
        v_d = _check_vector("v_d", v_d, self._shape)
        vdot_d = _check_vector("vdot_d", vdot_d, self._shape)
        H, c, G = self.model.reduced_model(np.asarray(x, dtype=float), v)
        return np.einsum("...ij,...j->...i", H, vdot_d) + c + G + self.gains.k * (v_d - v)


def make_tracker(
    law: str,
    r: int,
    gains: TrackerGains | None = None,
    dt: float = 0.002,
    model: ReducedModel | None = None,
    batch_shape: tuple[int, ...] = (),
) -> AdaptiveTracker | ProportionalTracker | ComputedTorqueTracker:
    """Build a tracker by name (one of TRACKER_LAWS)."""
    if law == "adaptive":
        return AdaptiveTracker(r, gains, dt, batch_shape)
    if law == "proportional":
        return ProportionalTracker(r, gains, dt, batch_shape)
    if law == "computed_torque":
        if model is None:
            raise NhInputError("computed_torque tracker needs a model (reduced_model(x, v))")
        return ComputedTorqueTracker(r, model, gains, dt, batch_shape)
    raise NhInputError(f"unknown tracker law {law!r}; expected one of {TRACKER_LAWS}")
