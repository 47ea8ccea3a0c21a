"""The paper's disturbance for the two-wheel robot (Section 4).

"d1 and d2 are modeled as the sum of a constant (bias) force with magnitude
equal to one half the maximum undisturbed control force and a zero-mean
Gaussian signal with standard deviation of one tenth the maximum undisturbed
control force."  Here

    d_k = bias + noise_std * n_k,     n_k ~ N(0, I) i.i.d.,

one draw per control period k (held over the period: zero-order hold, like
the control).  ``bias`` and ``noise_std`` are given by the caller (scalars or
per-component arrays); :func:`paper_disturbance` applies the paper's fractions
(1/2 and 1/10) to a caller-measured "maximum undisturbed control force".  The
plant does not measure that force itself: it depends on the controller and
the initial condition of an undisturbed run.

d is a world-frame force on the axle; the plant maps it to the reduced force
``R^T (d1, d2, 0) = (-d1 sin th + d2 cos th, 0)`` at every integrator stage,
with d held (``Plant.generalized_force_from_disturbance``).

Draws come from a seeded ``numpy.random.Generator`` and are cached by period
index, so the sequence is reproducible whatever order it is queried in.
"""

from __future__ import annotations

import math

import numpy as np
from nh_kinematics.errors import check_number
from numpy.typing import ArrayLike, NDArray

from .errors import PlantInputError

Array = NDArray[np.float64]


class PeriodicGaussianDisturbance:
    """Bias + i.i.d. Gaussian noise, resampled once per control period.

    Parameters
    ----------
    bias, noise_std:
        Scalars or arrays broadcastable to ``batch_shape + (dim,)``.
    period:
        Control period in seconds (the paper: 2 ms).
    seed:
        Seed (or ``numpy.random.SeedSequence``) of the generator.
    dim:
        Number of force components (2 for the planar world force).
    batch_shape:
        Leading shape for batched simulations (independent draws per sample).
    """

    def __init__(
        self,
        bias: ArrayLike,
        noise_std: ArrayLike,
        period: float = 0.002,
        seed: int | np.random.SeedSequence | None = 0,
        dim: int = 2,
        batch_shape: tuple[int, ...] = (),
    ) -> None:
        period = check_number("disturbance: period", period, error=PlantInputError)
        shape = tuple(batch_shape) + (int(dim),)
        self.bias = np.broadcast_to(np.asarray(bias, dtype=float), shape).copy()
        self.noise_std = np.broadcast_to(np.asarray(noise_std, dtype=float), shape).copy()
        if not (np.all(np.isfinite(self.bias)) and np.all(np.isfinite(self.noise_std))):
            raise PlantInputError("disturbance: bias and noise_std must be finite")
        if np.any(self.noise_std < 0):
            raise PlantInputError("disturbance: noise_std must be >= 0")
        self.period = float(period)
        self.shape = shape
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        """Restart the sequence from the seed."""
        self._rng = np.random.default_rng(self._seed)
        self._values: list[Array] = []

    def value(self, k: int) -> Array:
        """The held force of control period ``k`` (k = 0, 1, ...)."""
        if k < 0:
            raise PlantInputError(f"disturbance: period index k={k} must be >= 0")
        while len(self._values) <= k:
            noise = self._rng.standard_normal(self.shape)
            self._values.append(self.bias + self.noise_std * noise)
        return self._values[k].copy()

    def at_time(self, t: float) -> Array:
        """Zero-order hold: the value of the period containing time ``t``."""
        # the tiny tolerance puts t = k*period (up to rounding) into period k
        k = math.floor(t / self.period + 1e-9)
        return self.value(k)


def paper_disturbance(
    max_control_force: ArrayLike,
    period: float = 0.002,
    seed: int | None = 0,
    batch_shape: tuple[int, ...] = (),
) -> PeriodicGaussianDisturbance:
    """The paper's two-wheel disturbance: bias = F_max / 2, noise_std = F_max / 10.

    ``max_control_force`` is the caller's measurement of the maximum undisturbed
    control force (per component or a scalar), e.g. ``max_t |F_i(t)|`` over an
    undisturbed run from the same initial state.
    """
    fmax = np.asarray(max_control_force, dtype=float)
    return PeriodicGaussianDisturbance(
        0.5 * fmax, 0.1 * fmax, period=period, seed=seed, batch_shape=batch_shape
    )


# A start with a given key sees the same disturbance sequence whatever batch it
# runs in (so baselines and gain variants face identical disturbances), unlike
# one shared generator whose draws depend on the batch size. Streams are drawn
# in blocks (one call per start per ``block`` periods).
class KeyedGaussianDisturbance:
    """Bias + i.i.d. Gaussian noise per start, one seeded stream per key (seeded by (seed, key)).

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
            raise PlantInputError("disturbance: noise_std must be >= 0")
        if keys is None:
            keys = np.arange(shape[0])
        keys = np.asarray(keys)
        if keys.shape != (shape[0],) or not np.all(keys >= 0):
            raise PlantInputError(f"disturbance: keys must be {shape[0]} non-negative ints")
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
            raise PlantInputError(
                f"disturbance: {name} has shape {np.shape(value)}, not broadcastable to {shape}"
            ) from None
        if not np.all(np.isfinite(arr)):
            raise PlantInputError(f"disturbance: {name} must be finite")
        return arr

    def reset(self) -> None:
        """Restart every stream from its seed."""
        self._rngs = [np.random.default_rng([self.seed, int(key)]) for key in self.keys]
        self._first = -self._block  # first period index of the current block
        self._noise: Array | None = None

    def value(self, k: int) -> Array:
        """The held disturbance [B, dim] of control period k (k = 0, 1, ...)."""
        if k < 0:
            raise PlantInputError(f"disturbance: period index k={k} must be >= 0")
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
