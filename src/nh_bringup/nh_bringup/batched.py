"""Vectorised parts of the batched closed loop (``closed_loop.simulate_batch``).

Two pieces a batch of starts needs and the single-state blocks do not offer:

* :class:`BatchAdaptiveTracker` -- law (12) exactly as
  :class:`nh_adaptive_tracker.tracker.AdaptiveTracker` (same trapezoidal
  update, same formulas), but with **per-start gains** (k, sigma, beta may
  differ across the batch, so one batch can hold several experiments), a
  **per-start freeze** mask (the single tracker freezes all-or-nothing) and a
  batch-last memory layout (f[r, B], A[r, r, B], B[r, r^2, B]): every numpy
  operation then runs on whole contiguous blocks instead of tiny per-start
  matrices, which is what makes batches of 1000 cheap.  Results equal the
  single tracker's to rounding (the sums of the force are taken in another
  order); ``tests/experiments/test_closed_loop_batch.py`` checks it.
* :class:`KeyedGaussianDisturbance` -- the paper's bias + Gaussian noise,
  resampled every control period, with **one random stream per start**
  seeded by ``(seed, key)``.  A start with a given key sees the same
  disturbance sequence whatever batch it runs in (so baselines and gain
  variants face identical disturbances), unlike one shared generator whose
  draws depend on the batch size.  Streams are drawn in blocks (one call per
  start per ``block`` periods).

Neither knows anything about the dynamics (the tracker is model-free).
"""

from __future__ import annotations

import math

import numpy as np
from nh_kinematics.errors import NhInputError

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
    """Law (12) for a batch of B starts with per-start gains (module docstring).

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
        self.beta = per_start("beta", beta, self.batch)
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


class KeyedGaussianDisturbance:
    """Bias + i.i.d. Gaussian noise per start, one seeded stream per key (module docstring).

    ``bias`` and ``noise_std`` are scalars or arrays of shape [B] or [B, dim];
    ``keys`` are non-negative ints (default 0..B-1).  ``value(k)`` is the held
    force [B, dim] of control period k; periods must be visited in order from
    0 (a step back restarts the streams, which reproduces the same values).
    """

    def __init__(
        self,
        bias: float | Array,
        noise_std: float | Array,
        batch: int,
        seed: int = 0,
        keys: Array | None = None,
        dim: int = 2,
        block: int = 2048,
    ) -> None:
        shape = (int(batch), int(dim))
        self.bias = self._field("bias", bias, shape)
        self.noise_std = self._field("noise_std", noise_std, shape)
        if np.any(self.noise_std < 0):
            raise NhInputError("disturbance: noise_std must be >= 0")
        if keys is None:
            keys = np.arange(shape[0])
        keys = np.asarray(keys)
        if keys.shape != (shape[0],) or not np.all(keys >= 0):
            raise NhInputError(f"disturbance: keys must be {shape[0]} non-negative ints")
        self.keys = keys.astype(np.int64)
        self.seed = int(seed)
        self.shape = shape
        self._block = int(block)
        self._noisy = bool(np.any(self.noise_std > 0))
        self.reset()

    @staticmethod
    def _field(name: str, value: float | Array, shape: tuple[int, int]) -> Array:
        arr = np.asarray(value, dtype=float)
        if arr.ndim == 1:
            arr = arr[:, None]
        try:
            arr = np.broadcast_to(arr, shape).copy()
        except ValueError:
            raise NhInputError(
                f"disturbance: {name} has shape {np.shape(value)}, not broadcastable to {shape}"
            ) from None
        if not np.all(np.isfinite(arr)):
            raise NhInputError(f"disturbance: {name} must be finite")
        return arr

    def reset(self) -> None:
        """Restart every stream from its seed."""
        self._rngs = [np.random.default_rng([self.seed, int(key)]) for key in self.keys]
        self._first = -self._block  # first period index of the current block
        self._noise: Array | None = None

    def value(self, k: int) -> Array:
        """The held disturbance [B, dim] of control period k (k = 0, 1, ...)."""
        if k < 0:
            raise NhInputError(f"disturbance: period index k={k} must be >= 0")
        if not self._noisy:
            return self.bias.copy()
        if k < self._first:
            self.reset()
        while k >= self._first + self._block:
            n, d = self._block, self.shape[1]
            self._noise = np.stack([g.standard_normal((n, d)) for g in self._rngs], axis=1)
            self._first += self._block
        assert self._noise is not None
        return self.bias + self.noise_std * self._noise[k - self._first]


__all__ = ["BatchAdaptiveTracker", "KeyedGaussianDisturbance", "per_start"]
