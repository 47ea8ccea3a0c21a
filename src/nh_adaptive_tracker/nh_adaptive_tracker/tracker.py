"""Velocity trackers for the reduced dynamics F = H(x) vdot + D(x)[v v] + G(x).

The paper's tracker is law (12) (Colbaugh, Barany, Glass):

    e  = v_d - v
    F  = A vdot_d + B [v v_d] + f + k e
    f' = -sigma f + beta e
    A' = -sigma A + beta e vdot_d^T
    B' = -sigma B + beta e [v v_d]^T

with f, A, B zero at start and ``[a b]`` the Kronecker product. It uses no
model of H, D or G: this module must never import the plant.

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

All trackers accept leading batch dimensions (``v[..., r]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from nh_kinematics.errors import NhInputError

TRACKER_LAWS = ("adaptive", "proportional", "computed_torque")


@dataclass(frozen=True)
class TrackerGains:
    """Gains of law (12). Defaults are the paper's, used unchanged for all systems."""

    k: float = 10.0
    sigma: float = 0.1
    beta: float = 10.0

    def __post_init__(self) -> None:
        for name in ("k", "sigma", "beta"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise NhInputError(f"tracker gain {name}={value!r} must be a finite number > 0")


def kron_velocity(v: np.ndarray, v_d: np.ndarray) -> np.ndarray:
    """The paper's ``[v v_d]``: (v1 vd1, v1 vd2, ..., vr vdr), batched."""
    return (v[..., :, None] * v_d[..., None, :]).reshape(*v.shape[:-1], v.shape[-1] ** 2)


def _check_vector(name: str, value: np.ndarray, r: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape[-1:] != (r,):
        raise NhInputError(f"tracker: {name} has shape {arr.shape}, expected (..., {r})")
    # one sum is finite iff every entry is (barring overflow, then look closer);
    # a single sample is a handful of numbers, where this is 3x cheaper than isfinite
    if not math.isfinite(arr.sum()) and not np.all(np.isfinite(arr)):
        raise NhInputError(f"tracker: {name} contains non-finite values: {arr}")
    return arr


def _check_dt(dt: float) -> float:
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise NhInputError(f"tracker: sample period dt={dt!r} must be a finite number > 0")
    return float(dt)


class AdaptiveTracker:
    """Law (12), model-free, generic in the reduced dimension r.

    ``update`` is called once per sample with the measured v and the desired
    v_d, vdot_d of that sample; it advances f, A, B by one trapezoidal step
    (none at the first sample, where they are zero) and returns F.
    """

    law = "adaptive"

    def __init__(
        self,
        r: int,
        gains: TrackerGains | None = None,
        dt: float = 0.002,
        batch_shape: tuple[int, ...] = (),
    ) -> None:
        if not (isinstance(r, int) and r >= 1):
            raise NhInputError(f"tracker: reduced dimension r={r!r} must be a positive int")
        self.r = r
        self.gains = gains or TrackerGains()
        self.dt = _check_dt(dt)
        self.batch_shape = tuple(batch_shape)
        g = self.gains
        # Tustin coefficients of p' = -sigma p + beta u.
        self._decay = (1.0 - 0.5 * g.sigma * self.dt) / (1.0 + 0.5 * g.sigma * self.dt)
        self._gain = 0.5 * g.beta * self.dt / (1.0 + 0.5 * g.sigma * self.dt)
        self.reset()

    def reset(self) -> None:
        """Zero the adaptive elements (start, or after a time jump)."""
        shape, r = self.batch_shape, self.r
        self.f = np.zeros((*shape, r))
        self.A = np.zeros((*shape, r, r))
        self.B = np.zeros((*shape, r, r * r))
        # Integrands u = (e, e vdot_d^T, e [v v_d]^T) of the previous sample.
        self._prev: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def update(
        self, v: np.ndarray, v_d: np.ndarray, vdot_d: np.ndarray, freeze: bool = False
    ) -> np.ndarray:
        """Advance the adaptation one sample and return the reduced force F.

        ``freeze=True`` holds f, A, B (anti-windup while the actuators saturate);
        the integrand memory still moves on so the next step integrates only
        from this sample.
        """
        r = self.r
        v = _check_vector("v", v, r)
        v_d = _check_vector("v_d", v_d, r)
        vdot_d = _check_vector("vdot_d", vdot_d, r)
        e = v_d - v
        phi = kron_velocity(v, v_d)
        u_f = e  # beta is folded into self._gain
        u_a = e[..., :, None] * vdot_d[..., None, :]
        u_b = e[..., :, None] * phi[..., None, :]
        if self._prev is not None and not freeze:
            pf, pa, pb = self._prev
            self.f = self._decay * self.f + self._gain * (pf + u_f)
            self.A = self._decay * self.A + self._gain * (pa + u_a)
            self.B = self._decay * self.B + self._gain * (pb + u_b)
        self._prev = (u_f, u_a, u_b)
        return (
            (self.A @ vdot_d[..., None])[..., 0]
            + (self.B @ phi[..., None])[..., 0]
            + self.f
            + self.gains.k * e
        )

    def norms(self) -> tuple[float, float, float]:
        """(|f|, |A|_F, |B|_F) of an unbatched tracker, for diagnostics."""
        return (
            math.hypot(*self.f.ravel().tolist()),
            math.hypot(*self.A.ravel().tolist()),
            math.hypot(*self.B.ravel().tolist()),
        )


class ProportionalTracker:
    """Ablation: F = k e, no adaptation and no feed-forward."""

    law = "proportional"

    def __init__(self, r: int, gains: TrackerGains | None = None, dt: float = 0.002) -> None:
        self.r = r
        self.gains = gains or TrackerGains()
        self.dt = _check_dt(dt)

    def reset(self) -> None:
        """Nothing to reset (stateless)."""

    def update(
        self, v: np.ndarray, v_d: np.ndarray, vdot_d: np.ndarray, freeze: bool = False
    ) -> np.ndarray:
        v = _check_vector("v", v, self.r)
        v_d = _check_vector("v_d", v_d, self.r)
        return self.gains.k * (v_d - v)

    def norms(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)


class ReducedModel(Protocol):
    """What a computed-torque tracker is handed: F = H vdot + c + G at (x, v)."""

    def reduced_model(
        self, x: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


class ComputedTorqueTracker:
    """Baseline with a given (possibly wrong) model, for comparison only.

    F = H vdot_d + c(x, v) + G + k e, i.e. exact feed-forward plus the same
    velocity feedback as law (12). Needs the configuration x, so its update
    takes it explicitly (``set_state`` before ``update`` in the common API).
    """

    law = "computed_torque"

    def __init__(
        self, r: int, model: ReducedModel, gains: TrackerGains | None = None, dt: float = 0.002
    ) -> None:
        self.r = r
        self.model = model
        self.gains = gains or TrackerGains()
        self.dt = _check_dt(dt)
        self._x: np.ndarray | None = None

    def reset(self) -> None:
        """Stateless apart from the configuration of the current sample."""

    def set_state(self, x: np.ndarray) -> None:
        self._x = np.asarray(x, dtype=float)

    def update(
        self, v: np.ndarray, v_d: np.ndarray, vdot_d: np.ndarray, freeze: bool = False
    ) -> np.ndarray:
        if self._x is None:
            raise NhInputError("computed-torque tracker: set_state(x) must be called first")
        v = _check_vector("v", v, self.r)
        v_d = _check_vector("v_d", v_d, self.r)
        vdot_d = _check_vector("vdot_d", vdot_d, self.r)
        H, c, G = self.model.reduced_model(self._x, v)
        return np.einsum("...ij,...j->...i", H, vdot_d) + c + G + self.gains.k * (v_d - v)

    def norms(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)


# --------------------------------------------------------------------- batches
# Law (12) for many starts at once (experiments, sweeps): the same trapezoidal
# update as AdaptiveTracker, with per-start gains and freeze and a batch-last
# memory layout (f[r, B], A[r, r, B], B[r, r^2, B]) so that every numpy
# operation runs on whole contiguous blocks. Equal to AdaptiveTracker to
# rounding (tests/experiments/test_closed_loop_batch.py).

Array = np.ndarray


def per_start(name: str, value: float | Array, size: int, positive: bool = True) -> Array:
    """``value`` (scalar or shape (size,)) as a float array of shape (size,), validated."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != size):
        raise NhInputError(f"per-start {name} has shape {arr.shape}, expected () or ({size},)")
    arr = np.broadcast_to(arr, (size,)).copy()
    if not np.all(np.isfinite(arr)):
        raise NhInputError(f"per-start {name} must be finite, got {arr}")
    if positive and not np.all(arr > 0):
        raise NhInputError(f"per-start {name} must be > 0, got {arr}")
    if not positive and not np.all(arr >= 0):
        raise NhInputError(f"per-start {name} must be >= 0, got {arr}")
    return arr


class BatchAdaptiveTracker:
    """Law (12) for a batch of B starts with per-start gains (see the comment above).

    ``update(v, v_d, vdot_d, freeze)`` takes ``[B, r]`` arrays like the single
    tracker and returns F ``[B, r]``; ``freeze`` is None or a bool mask ``[B]``
    (starts whose previous command saturated keep f, A, B for this sample).
    """

    law = "adaptive"

    def __init__(
        self,
        r: int,
        k: float | Array,
        sigma: float | Array,
        beta: float | Array,
        dt: float,
        batch: int,
    ) -> None:
        if not (isinstance(r, int) and r >= 1):
            raise NhInputError(f"tracker: reduced dimension r={r!r} must be a positive int")
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
            raise NhInputError(f"tracker: sample period dt={dt!r} must be a finite number > 0")
        self.r, self.batch, self.dt = r, int(batch), float(dt)
        self.k = per_start("k", k, self.batch)
        self.sigma = per_start("sigma", sigma, self.batch)
        # beta = 0 is allowed: f, A, B then stay zero and F = k e (the proportional law)
        self.beta = per_start("beta", beta, self.batch, positive=False)
        # Tustin coefficients of p' = -sigma p + beta u (as AdaptiveTracker).
        hs = 0.5 * self.sigma * self.dt
        self._decay = (1.0 - hs) / (1.0 + hs)
        self._gain = 0.5 * self.beta * self.dt / (1.0 + hs)
        self.reset()

    def reset(self) -> None:
        """Zero the adaptive elements of every start."""
        r, b = self.r, self.batch
        self.f = np.zeros((r, b))
        self.A = np.zeros((r, r, b))
        self.B = np.zeros((r, r * r, b))
        self._prev: tuple[Array, Array, Array] | None = None

    def reset_starts(self, mask: Array) -> None:
        """Zero the adaptive elements (and the integrand memory) of the starts in ``mask``."""
        m = np.asarray(mask, dtype=bool)
        self.f[:, m] = 0.0
        self.A[:, :, m] = 0.0
        self.B[:, :, m] = 0.0
        if self._prev is not None:
            for p in self._prev:
                p[..., m] = 0.0

    def update(
        self, v: Array, v_d: Array, vdot_d: Array, freeze: Array | bool | None = None
    ) -> Array:
        """Advance the adaptation one sample (trapezoidal) and return F ``[B, r]``."""
        r, b = self.r, self.batch
        shape = (b, r)
        if np.shape(v) != shape or np.shape(v_d) != shape or np.shape(vdot_d) != shape:
            raise NhInputError(
                f"tracker: v, v_d, vdot_d have shapes {np.shape(v)}, {np.shape(v_d)}, "
                f"{np.shape(vdot_d)}; expected {shape}"
            )
        vt = np.ascontiguousarray(np.transpose(v))
        vdt = np.ascontiguousarray(np.transpose(v_d))
        adt = np.ascontiguousarray(np.transpose(vdot_d))
        e = vdt - vt
        phi = (vt[:, None, :] * vdt[None, :, :]).reshape(r * r, b)  # [v v_d], batch last
        u_a = e[:, None, :] * adt[None, :, :]
        u_b = e[:, None, :] * phi[None, :, :]
        if self._prev is not None:
            mask = None
            if freeze is not None and np.any(freeze):
                mask = np.broadcast_to(np.asarray(freeze, dtype=bool), (b,))
            pf, pa, pb = self._prev
            decay, gain = self._decay, self._gain
            f = decay * self.f + gain * (pf + e)
            A = decay * self.A + gain * (pa + u_a)
            B = decay * self.B + gain * (pb + u_b)
            if mask is not None:
                f = np.where(mask, self.f, f)
                A = np.where(mask, self.A, A)
                B = np.where(mask, self.B, B)
            self.f, self.A, self.B = f, A, B
        self._prev = (e, u_a, u_b)
        F = (self.A * adt[None, :, :]).sum(axis=1)
        F += (self.B * phi[None, :, :]).sum(axis=1)
        F += self.f
        F += self.k * e
        return F.T

    def norms(self) -> tuple[Array, Array, Array]:
        """Per-start (|f|, |A|_F, |B|_F), each of shape [B]."""
        return (
            np.sqrt((self.f**2).sum(axis=0)),
            np.sqrt((self.A**2).sum(axis=(0, 1))),
            np.sqrt((self.B**2).sum(axis=(0, 1))),
        )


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
        return ProportionalTracker(r, gains, dt)
    if law == "computed_torque":
        if model is None:
            raise NhInputError("computed_torque tracker needs a model (reduced_model(x, v))")
        return ComputedTorqueTracker(r, model, gains, dt)
    raise NhInputError(f"unknown tracker law {law!r}; expected one of {TRACKER_LAWS}")
