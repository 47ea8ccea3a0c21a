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
        if not (math.isfinite(period) and period > 0):
            raise PlantInputError(f"disturbance: period={period!r} must be finite and > 0")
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
